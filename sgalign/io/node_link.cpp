#include "sgalign/io/node_link.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <set>
#include <tuple>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>

#include "sgalign/core/predicates.h"
#include "sgalign/io/class_names.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/json_util.h"
#include "sgalign/io/node_link_document.h"

namespace sgalign {
namespace {

using json_io::Json;
using OrderedJson = nlohmann::ordered_json;

constexpr std::initializer_list<const char*> kLabelKeys = {"label", "name", "semantic_label",
                                                           "class", "category"};
constexpr std::initializer_list<const char*> kPositionKeys = {"centroid", "position", "pos",
                                                              "center", "centre"};
constexpr std::initializer_list<const char*> kBoxKeys = {"bbox", "bounding_box", "box"};
constexpr std::initializer_list<const char*> kPredicateKeys = {"predicate", "relation", "label",
                                                               "type"};

// The first of `keys` that `j` has, or nullptr.
const char* FirstPresent(const Json& j, std::initializer_list<const char*> keys) {
  for (const char* key : keys) {
    if (j.contains(key)) return key;
  }
  return nullptr;
}

// A node id as written in the file, for messages: 12 or "O12".
std::string IdText(const Json& id) {
  return id.dump(-1, ' ', false, Json::error_handler_t::replace);
}

StatusOr<std::string> ReadLabel(const Json& j, std::int32_t* nyu40) {
  const char* key = FirstPresent(j, kLabelKeys);
  if (key == nullptr) {
    return InvalidArgument(
        "no label (looked for \"label\", \"name\", \"semantic_label\", "
        "\"class\", \"category\")");
  }
  const Json& v = j[key];
  if (v.is_string()) return v.get<std::string>();
  if (!v.is_number_integer()) {
    return InvalidArgument("\"{}\": expected a string or a class number, found {}", key,
                           v.is_number() ? "a fractional number" : json_io::TypeName(v));
  }
  SGALIGN_ASSIGN_OR_RETURN(std::int32_t n, json_io::ToInt32(v, key));
  if (const auto name = Nyu40ClassName(n)) {
    *nyu40 = n;
    return std::string(*name);
  }
  return fmt::format("class-{}", n);
}

// {"min", "max"} or {"centre" | "center", "size" | "extent" | "dimensions", "rotation"?}.
StatusOr<ObjectBox> ReadBox(const Json& j, std::string_view key) {
  if (!j.is_object()) {
    return InvalidArgument("\"{}\": expected an object, found {}", key, json_io::TypeName(j));
  }
  ObjectBox box;
  if (j.contains("min") && j.contains("max")) {
    SGALIGN_ASSIGN_OR_RETURN(Eigen::Vector3f lo, json_io::ToVector3f(j["min"], "min"));
    SGALIGN_ASSIGN_OR_RETURN(Eigen::Vector3f hi, json_io::ToVector3f(j["max"], "max"));
    if ((hi - lo).minCoeff() < 0.F) return InvalidArgument("\"{}\": min exceeds max", key);
    box.centre = 0.5F * (lo + hi);
    box.size = hi - lo;
    return box;
  }
  const char* centre = FirstPresent(j, {"centre", "center"});
  const char* size = FirstPresent(j, {"size", "extent", "dimensions"});
  if (centre == nullptr || size == nullptr) {
    return InvalidArgument("\"{}\": expected {{\"min\", \"max\"}} or {{\"centre\", \"size\"}}",
                           key);
  }
  SGALIGN_ASSIGN_OR_RETURN(box.centre, json_io::ToVector3f(j[centre], centre));
  SGALIGN_ASSIGN_OR_RETURN(box.size, json_io::ToVector3f(j[size], size));
  if (j.contains("rotation")) {
    SGALIGN_ASSIGN_OR_RETURN(box.rotation, json_io::ToMatrix3fRowMajor(j["rotation"], "rotation"));
  }
  return box;
}

StatusOr<AttributeMap> ReadAttributes(const Json& j) {
  AttributeMap attributes;
  if (j.is_array()) {
    SGALIGN_ASSIGN_OR_RETURN(attributes["other"], json_io::ToStringList(j, "attributes"));
    return attributes;
  }
  if (!j.is_object()) {
    return InvalidArgument(
        "attributes: expected an object of word lists or a list of words, "
        "found {}",
        json_io::TypeName(j));
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.value().is_string()) {
      attributes[it.key()].push_back(it.value().get<std::string>());
      continue;
    }
    SGALIGN_ASSIGN_OR_RETURN(attributes[it.key()],
                             json_io::ToStringList(it.value(), "attributes." + it.key()));
  }
  return attributes;
}

// Everything of a node but its id.
Status ReadNodeBody(const Json& j, SceneObject& o) {
  SGALIGN_ASSIGN_OR_RETURN(o.label, ReadLabel(j, &o.nyu40));
  if (const char* key = FirstPresent(j, kPositionKeys)) {
    SGALIGN_ASSIGN_OR_RETURN(o.centroid, json_io::ToVector3f(j[key], key));
  }
  if (const char* key = FirstPresent(j, kBoxKeys)) {
    SGALIGN_ASSIGN_OR_RETURN(o.box, ReadBox(j[key], key));
  }
  if (j.contains("attributes")) {
    SGALIGN_ASSIGN_OR_RETURN(o.attributes, ReadAttributes(j["attributes"]));
  }
  for (auto [key, field] : {std::pair{"global_id", &o.global_id}, std::pair{"nyu40", &o.nyu40},
                            std::pair{"eigen13", &o.eigen13}, std::pair{"rio27", &o.rio27}}) {
    if (j.contains(key)) {
      SGALIGN_ASSIGN_OR_RETURN(*field, json_io::ToInt32Loose(j[key], key));
    }
  }
  return Status::Ok();
}

// "Standing_On" -> "standing on".
std::string NormalisedPredicateName(std::string name) {
  for (char& c : name) {
    c = c == '_' ? ' ' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return name;
}

// The predicate of a link. A type that is no 3DSSG predicate (or none at all) is 0 and its name
// (or "(no type)") goes to `unknown`.
StatusOr<std::int32_t> ReadPredicate(const Json& link, std::string* unknown) {
  const char* key = FirstPresent(link, kPredicateKeys);
  if (key == nullptr) {
    *unknown = "(no type)";
    return 0;
  }
  const Json& v = link[key];
  if (v.is_string()) {
    const std::string name = v.get<std::string>();
    if (const auto index = PredicateIndex(NormalisedPredicateName(name))) return *index;
    *unknown = name;
    return 0;
  }
  if (!v.is_number_integer()) {
    return InvalidArgument("\"{}\": expected a predicate name or index, found {}", key,
                           v.is_number() ? "a fractional number" : json_io::TypeName(v));
  }
  SGALIGN_ASSIGN_OR_RETURN(std::int32_t index, json_io::ToInt32(v, key));
  if (!IsValidPredicate(index)) {
    return InvalidArgument("predicate index {} is outside 0..{}", index, kNumPredicates - 1);
  }
  return index;
}

// Reads the nodes into g.objects; `ids` maps each node id's JSON text to its object id.
Status ReadNodes(const Json& nodes, const ValidationLimits& limits, SceneGraph& g,
                 std::unordered_map<std::string, std::int32_t>& ids,
                 std::vector<std::string>& notes) {
  if (nodes.size() > limits.max_objects) {
    return ResourceExhausted("{} nodes exceed the limit of {}", nodes.size(), limits.max_objects);
  }
  bool integer_ids = true;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!nodes[i].is_object() || !nodes[i].contains("id")) {
      return InvalidArgument("nodes[{}]: expected an object with an \"id\"", i);
    }
    integer_ids = integer_ids && json_io::ToInt32(nodes[i]["id"], "id").ok();
  }
  if (!integer_ids) {
    notes.push_back("node ids are not all 32-bit integers: objects numbered 1..n in file order");
  }
  g.objects.reserve(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const Json& node = nodes[i];
    const std::string id_text = IdText(node["id"]);
    SceneObject o;
    o.id = integer_ids ? *json_io::ToInt32(node["id"], "id") : static_cast<std::int32_t>(i + 1);
    if (!ids.emplace(id_text, o.id).second) {
      return InvalidArgument("nodes[{}]: node id {} listed twice", i, id_text);
    }
    SGALIGN_RETURN_IF_ERROR(ReadNodeBody(node, o).WithContext(fmt::format("node {}", id_text)));
    g.objects.push_back(std::move(o));
  }
  return Status::Ok();
}

Status ReadLinks(const Json& links, std::string_view links_key, bool directed,
                 const ValidationLimits& limits,
                 const std::unordered_map<std::string, std::int32_t>& ids, SceneGraph& g,
                 std::vector<std::string>& notes) {
  std::set<std::tuple<std::int32_t, std::int32_t, std::int32_t>> seen;
  std::map<std::string, std::size_t> unknown_types;
  std::size_t unknown_links = 0;
  for (std::size_t i = 0; i < links.size(); ++i) {
    const std::string where = fmt::format("{}[{}]", links_key, i);
    const Json& link = links[i];
    if (!link.is_object()) {
      return InvalidArgument("{}: expected an object, found {}", where, json_io::TypeName(link));
    }
    std::int32_t ends[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      const char* end = k == 0 ? "source" : "target";
      if (!link.contains(end)) return InvalidArgument("{}: no \"{}\"", where, end);
      const auto it = ids.find(IdText(link[end]));
      if (it == ids.end()) {
        return InvalidArgument("{}: {} {} is not a node", where, end, IdText(link[end]));
      }
      ends[k] = it->second;
    }
    std::string unknown;
    auto predicate = ReadPredicate(link, &unknown);
    if (!predicate.ok()) return predicate.status().WithContext(where);
    if (!unknown.empty()) {
      ++unknown_types[unknown];
      ++unknown_links;
    }
    for (int k = 0; k < (directed ? 1 : 2); ++k) {
      const Relationship r{ends[k], ends[1 - k], *predicate};
      if (!seen.emplace(r.subject_id, r.object_id, r.predicate).second) continue;
      if (g.relationships.size() >= limits.max_relationships) {
        return ResourceExhausted("more than {} relationships", limits.max_relationships);
      }
      g.relationships.push_back(r);
    }
  }
  if (unknown_links > 0) {
    std::vector<std::string> types;
    for (const auto& [name, n] : unknown_types) types.push_back(fmt::format("{} ({})", name, n));
    notes.push_back(fmt::format("{} link{} without a 3DSSG predicate read as \"none\": {}",
                                unknown_links, unknown_links == 1 ? "" : "s",
                                fmt::join(types, ", ")));
  }
  return Status::Ok();
}

StatusOr<std::string> SceneIdOf(const Json& doc, std::string_view fallback) {
  if (!doc.contains("graph") || !doc["graph"].is_object()) return std::string(fallback);
  const Json& graph = doc["graph"];
  for (const char* key : {"scene_id", "name"}) {
    if (!graph.contains(key)) continue;
    SGALIGN_ASSIGN_OR_RETURN(std::string id,
                             json_io::ToString(graph[key], "graph." + std::string(key)));
    if (!id.empty()) return id;
  }
  return std::string(fallback);
}

StatusOr<NodeLinkScene> ReadDocument(const Json& doc, std::string_view fallback_scene_id,
                                     const ValidationLimits& limits) {
  if (!IsNodeLinkDocument(doc)) {
    return InvalidArgument("expected a node-link graph {{\"nodes\": [...], \"links\": [...]}}");
  }
  if (doc.contains("links") && doc.contains("edges")) {
    return InvalidArgument("both \"links\" and \"edges\": which are the graph's links?");
  }
  NodeLinkScene out;
  SceneGraph& g = out.scene;
  SGALIGN_ASSIGN_OR_RETURN(g.scene_id, SceneIdOf(doc, fallback_scene_id));
  bool directed = false;
  if (doc.contains("directed")) {
    if (!doc["directed"].is_boolean()) {
      return InvalidArgument("\"directed\": expected true or false, found {}",
                             json_io::TypeName(doc["directed"]));
    }
    directed = doc["directed"].get<bool>();
  }
  if (!directed) {
    out.notes.push_back(doc.contains("directed")
                            ? "undirected graph: every link read in both directions"
                            : "no \"directed\" key: read as undirected (as networkx does), every "
                              "link in both directions");
  }
  std::unordered_map<std::string, std::int32_t> ids;
  SGALIGN_RETURN_IF_ERROR(ReadNodes(doc["nodes"], limits, g, ids, out.notes));
  const char* links_key = doc.contains("links") ? "links" : "edges";
  SGALIGN_RETURN_IF_ERROR(
      ReadLinks(doc[links_key], links_key, directed, limits, ids, g, out.notes));
  SGALIGN_RETURN_IF_ERROR(ValidateSceneGraph(g, limits));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Writing

// The shortest decimal that reads back as the same float (not its exact double expansion).
double Shortest(float v) { return std::stod(fmt::format("{}", v)); }

OrderedJson VecJson(const Eigen::Vector3f& v) {
  return OrderedJson::array({Shortest(v.x()), Shortest(v.y()), Shortest(v.z())});
}

OrderedJson NodeJson(const SceneObject& o) {
  OrderedJson node{{"id", o.id}, {"label", o.label}};
  if (!o.attributes.empty()) {
    OrderedJson attributes = OrderedJson::object();
    for (const auto& [kind, words] : o.attributes) attributes[kind] = words;
    node["attributes"] = std::move(attributes);
  }
  std::optional<Eigen::Vector3f> centroid = o.centroid;
  if (!centroid && !o.points.empty()) centroid = ObjectPosition(o);
  if (centroid) node["centroid"] = VecJson(*centroid);
  if (o.box) {
    OrderedJson box{{"centre", VecJson(o.box->centre)}, {"size", VecJson(o.box->size)}};
    if (o.box->rotation != Eigen::Matrix3f::Identity()) {
      OrderedJson rotation = OrderedJson::array();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) rotation.push_back(Shortest(o.box->rotation(r, c)));
      }
      box["rotation"] = std::move(rotation);
    }
    node["box"] = std::move(box);
  }
  for (auto [key, value] : {std::pair{"global_id", o.global_id}, std::pair{"nyu40", o.nyu40},
                            std::pair{"eigen13", o.eigen13}, std::pair{"rio27", o.rio27}}) {
    if (value != 0) node[key] = value;
  }
  return node;
}

bool Finite(const SceneObject& o) {
  if (o.centroid && !o.centroid->allFinite()) return false;
  if (o.box &&
      !(o.box->centre.allFinite() && o.box->size.allFinite() && o.box->rotation.allFinite())) {
    return false;
  }
  return std::all_of(o.points.xyz.begin(), o.points.xyz.end(),
                     [](const Eigen::Vector3f& p) { return p.allFinite(); });
}

}  // namespace

bool IsNodeLinkDocument(const nlohmann::json& doc) {
  if (!doc.is_object() || !doc.contains("nodes") || !doc["nodes"].is_array()) return false;
  return (doc.contains("links") && doc["links"].is_array()) ||
         (doc.contains("edges") && doc["edges"].is_array());
}

StatusOr<NodeLinkScene> SceneFromNodeLinkDocument(const nlohmann::json& doc,
                                                  std::string_view fallback_scene_id,
                                                  const ValidationLimits& limits) {
  try {
    return ReadDocument(doc, fallback_scene_id, limits);
  } catch (const Json::exception& e) {  // not expected: every access is type-checked first
    return InvalidArgument("malformed node-link JSON: {}", e.what());
  }
}

StatusOr<NodeLinkScene> ParseNodeLinkJson(std::string_view text, std::string_view fallback_scene_id,
                                          const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(Json doc, json_io::ParseJson(text));
  return SceneFromNodeLinkDocument(doc, fallback_scene_id, limits);
}

StatusOr<NodeLinkScene> ReadNodeLinkJson(const std::filesystem::path& file,
                                         const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(file));
  auto scene = ParseNodeLinkJson(text, file.stem().string(), limits);
  if (!scene.ok()) return scene.status().WithContext(file.string());
  return scene;
}

std::string SceneGraphToNodeLinkJson(const SceneGraph& scene) {
  OrderedJson nodes = OrderedJson::array();
  for (const SceneObject& o : scene.objects) nodes.push_back(NodeJson(o));
  OrderedJson links = OrderedJson::array();
  std::map<std::pair<std::int32_t, std::int32_t>, int> keys;  // networkx multigraph edge keys
  for (const Relationship& r : scene.relationships) {
    OrderedJson link{{"source", r.subject_id}, {"target", r.object_id}};
    if (IsValidPredicate(r.predicate)) {
      link["predicate"] = std::string(kPredicates[static_cast<std::size_t>(r.predicate)]);
    } else {
      link["predicate"] = r.predicate;  // the reader rejects it, as it should
    }
    link["key"] = keys[{r.subject_id, r.object_id}]++;
    links.push_back(std::move(link));
  }
  const OrderedJson doc{{"directed", true},
                        {"multigraph", true},
                        {"graph", {{"scene_id", scene.scene_id}}},
                        {"nodes", std::move(nodes)},
                        {"links", std::move(links)}};
  return doc.dump(2, ' ', false, OrderedJson::error_handler_t::replace) + "\n";
}

Status WriteNodeLinkJson(const std::filesystem::path& file, const SceneGraph& scene) {
  const std::string name = scene.scene_id.empty() ? "<unnamed scene>" : scene.scene_id;
  for (const SceneObject& o : scene.objects) {
    if (!Finite(o)) {
      return InvalidArgument("{}: scene {}: object {} has a non-finite coordinate", file.string(),
                             name, o.id);
    }
  }
  for (std::size_t i = 0; i < scene.relationships.size(); ++i) {
    if (!IsValidPredicate(scene.relationships[i].predicate)) {
      return InvalidArgument("{}: scene {}: relationship {} has predicate index {}", file.string(),
                             name, i, scene.relationships[i].predicate);
    }
  }
  return WriteFileAtomically(file, SceneGraphToNodeLinkJson(scene));
}

}  // namespace sgalign

#include "sgalign/io/rscan.h"

#include <optional>
#include <set>
#include <system_error>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <fmt/format.h>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "sgalign/core/predicates.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/json_util.h"
#include "sgalign/io/labelled_cloud.h"
#include "sgalign/io/npy.h"
#include "sgalign/io/ply.h"

namespace sgalign {
namespace {

using json_io::Json;
using json_io::ToInt32Loose;
using OrderedJson = nlohmann::ordered_json;

Status CheckScanId(const std::string& id) {
  if (id.empty() || id == "." || id == ".." || id.find('/') != std::string::npos ||
      id.find('\\') != std::string::npos || id.find('\0') != std::string::npos) {
    return InvalidArgument("scan id \"{}\" cannot name a scan folder", id);
  }
  return Status::Ok();
}

StatusOr<std::string> ScanIdOf(const Json& entry) {
  if (!entry.is_object()) {
    return InvalidArgument("expected a scan object, found {}", json_io::TypeName(entry));
  }
  if (!entry.contains("scan")) return InvalidArgument("scan entry without \"scan\"");
  const Json& id = entry["scan"];
  std::string scan;
  if (id.is_string()) {
    scan = id.get<std::string>();
  } else if (id.is_number_integer()) {
    scan = std::to_string(id.get<std::int64_t>());
  } else {
    return InvalidArgument("\"scan\" must be a string, found {}", json_io::TypeName(id));
  }
  SGALIGN_RETURN_IF_ERROR(CheckScanId(scan));
  return scan;
}

// The "scans" array of a 3DSSG file.
StatusOr<const Json*> ScansOf(const Json& doc) {
  if (!doc.is_object() || !doc.contains("scans") || !doc["scans"].is_array()) {
    return InvalidArgument("expected {{\"scans\": [...]}}");
  }
  return &doc["scans"];
}

StatusOr<AttributeMap> ReadAttributes(const Json& j) {
  if (!j.is_object()) {
    return InvalidArgument("attributes: expected an object, found {}", json_io::TypeName(j));
  }
  AttributeMap attributes;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.value().is_string()) {  // a single word
      attributes[it.key()].push_back(it.value().get<std::string>());
      continue;
    }
    SGALIGN_ASSIGN_OR_RETURN(attributes[it.key()],
                             json_io::ToStringList(it.value(), "attributes." + it.key()));
  }
  return attributes;
}

StatusOr<SceneObject> ReadObject(const Json& j) {
  if (!j.is_object()) return InvalidArgument("expected an object, found {}", json_io::TypeName(j));
  if (!j.contains("id")) return InvalidArgument("object without \"id\"");
  SceneObject o;
  SGALIGN_ASSIGN_OR_RETURN(o.id, ToInt32Loose(j["id"], "id"));
  auto body = [&]() -> Status {
    if (!j.contains("label")) return InvalidArgument("no \"label\"");
    SGALIGN_ASSIGN_OR_RETURN(o.label, json_io::ToString(j["label"], "label"));
    for (auto [key, field] : {std::pair{"global_id", &o.global_id}, std::pair{"nyu40", &o.nyu40},
                              std::pair{"eigen13", &o.eigen13}, std::pair{"rio27", &o.rio27}}) {
      if (j.contains(key)) {
        SGALIGN_ASSIGN_OR_RETURN(*field, ToInt32Loose(j[key], key));
      }
    }
    if (j.contains("ply_color")) {
      SGALIGN_ASSIGN_OR_RETURN(o.ply_color, json_io::ToString(j["ply_color"], "ply_color"));
    }
    if (j.contains("attributes")) {
      SGALIGN_ASSIGN_OR_RETURN(o.attributes, ReadAttributes(j["attributes"]));
    }
    if (j.contains("affordances")) {
      SGALIGN_ASSIGN_OR_RETURN(o.affordances,
                               json_io::ToStringList(j["affordances"], "affordances"));
    }
    return Status::Ok();
  };
  SGALIGN_RETURN_IF_ERROR(body().WithContext(fmt::format("object {}", o.id)));
  return o;
}

StatusOr<std::vector<SceneGraph>> ScansFromObjectsJson(const Json& doc,
                                                       const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(const Json* scans, ScansOf(doc));
  std::vector<SceneGraph> graphs;
  graphs.reserve(scans->size());
  std::unordered_set<std::string> seen;
  for (std::size_t s = 0; s < scans->size(); ++s) {
    const Json& entry = (*scans)[s];
    auto id = ScanIdOf(entry);
    if (!id.ok()) return id.status().WithContext(fmt::format("scans[{}]", s));
    const std::string where = "scan " + *id;
    if (!seen.insert(*id).second) return InvalidArgument("{}: listed twice", where);
    if (!entry.contains("objects") || !entry["objects"].is_array()) {
      return InvalidArgument("{}: \"objects\" must be an array", where);
    }
    const Json& objects = entry["objects"];
    if (objects.size() > limits.max_objects) {
      return ResourceExhausted("{}: {} objects exceed the limit of {}", where, objects.size(),
                               limits.max_objects);
    }
    SceneGraph g;
    g.scene_id = *id;
    g.objects.reserve(objects.size());
    for (std::size_t i = 0; i < objects.size(); ++i) {
      auto o = ReadObject(objects[i]);
      if (!o.ok()) return o.status().WithContext(fmt::format("{}: objects[{}]", where, i));
      g.objects.push_back(std::move(*o));
    }
    graphs.push_back(std::move(g));
  }
  return graphs;
}

StatusOr<Relationship> ReadRelationship(const Json& j) {
  if (!j.is_array() || (j.size() != 3 && j.size() != 4)) {
    return InvalidArgument("expected [subject, object, predicate index, predicate name]");
  }
  Relationship r;
  SGALIGN_ASSIGN_OR_RETURN(r.subject_id, ToInt32Loose(j[0], "subject"));
  SGALIGN_ASSIGN_OR_RETURN(r.object_id, ToInt32Loose(j[1], "object"));
  SGALIGN_ASSIGN_OR_RETURN(r.predicate, ToInt32Loose(j[2], "predicate index"));
  if (!IsValidPredicate(r.predicate)) {
    return InvalidArgument("predicate index {} is outside 0..{}", r.predicate, kNumPredicates - 1);
  }
  if (j.size() == 4) {
    SGALIGN_ASSIGN_OR_RETURN(std::string name, json_io::ToString(j[3], "predicate name"));
    const std::string_view expected = kPredicates[static_cast<std::size_t>(r.predicate)];
    if (name != expected) {
      const auto index = PredicateIndex(name);
      if (!index) {
        return InvalidArgument("unknown predicate name \"{}\" (index {} is \"{}\")", name,
                               r.predicate, expected);
      }
      return InvalidArgument("predicate index {} is \"{}\" but the name says \"{}\" (index {})",
                             r.predicate, expected, name, *index);
    }
  }
  return r;
}

Status AttachRelationships(const Json& doc, std::vector<SceneGraph>& graphs,
                           const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(const Json* scans, ScansOf(doc));
  std::unordered_map<std::string, SceneGraph*> by_id;
  for (SceneGraph& g : graphs) by_id.emplace(g.scene_id, &g);
  std::unordered_map<const SceneGraph*, std::set<std::tuple<int, int, int>>> seen;
  for (std::size_t s = 0; s < scans->size(); ++s) {
    const Json& entry = (*scans)[s];
    auto id = ScanIdOf(entry);
    if (!id.ok()) return id.status().WithContext(fmt::format("scans[{}]", s));
    auto it = by_id.find(*id);
    if (it == by_id.end()) continue;  // a scan objects.json does not list
    SceneGraph& g = *it->second;
    const std::string where = "scan " + *id;
    if (!entry.contains("relationships") || !entry["relationships"].is_array()) {
      return InvalidArgument("{}: \"relationships\" must be an array", where);
    }
    const Json& rels = entry["relationships"];
    if (g.relationships.size() + rels.size() > limits.max_relationships) {
      return ResourceExhausted("{}: more than {} relationships", where, limits.max_relationships);
    }
    auto& unique = seen[&g];
    for (std::size_t i = 0; i < rels.size(); ++i) {
      auto r = ReadRelationship(rels[i]);
      if (!r.ok()) return r.status().WithContext(fmt::format("{}: relationship {}", where, i));
      if (unique.emplace(r->subject_id, r->object_id, r->predicate).second) {
        g.relationships.push_back(*r);
      }
    }
  }
  return Status::Ok();
}

StatusOr<Json> ReadJsonFile(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(file));
  auto doc = json_io::ParseJson(text);
  if (!doc.ok()) return doc.status().WithContext(file.string());
  return doc;
}

StatusOr<LabelledCloud> ReadScanCloud(const std::filesystem::path& file) {
  if (file.extension() == ".npy") return ReadSubscanNpy(file);
  return ReadLabelledPly(file);
}

// Distributes the labelled cloud's points to the graph's objects by objectId.
void AttachCloud(LabelledCloud cloud, bool keep_scan_cloud, SceneGraph& g) {
  std::unordered_map<std::int32_t, std::size_t> index;
  index.reserve(g.objects.size());
  for (std::size_t k = 0; k < g.objects.size(); ++k) index.emplace(g.objects[k].id, k);
  std::vector<std::size_t> counts(g.objects.size(), 0);
  std::vector<std::int64_t> owner(cloud.size(), -1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    auto it = index.find(cloud.object_id[i]);
    if (it == index.end()) continue;
    owner[i] = static_cast<std::int64_t>(it->second);
    ++counts[it->second];
  }
  const bool colour = cloud.points.has_color();
  for (std::size_t k = 0; k < g.objects.size(); ++k) {
    g.objects[k].points.xyz.reserve(counts[k]);
    if (colour) g.objects[k].points.rgb.reserve(counts[k]);
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (owner[i] < 0) continue;
    PointCloud& p = g.objects[static_cast<std::size_t>(owner[i])].points;
    p.xyz.push_back(cloud.points.xyz[i]);
    if (colour) p.rgb.push_back(cloud.points.rgb[i]);
  }
  if (keep_scan_cloud) {
    g.scan_cloud = ScanCloud{std::move(cloud.points), std::move(cloud.object_id)};
  }
}

// Rotation whose columns are the box axes given by a semseg file: re-orthonormalised when off
// by rounding, the third axis negated when the set is left-handed (the same box).
StatusOr<Eigen::Matrix3f> BoxRotationFromAxes(const std::vector<float>& axes) {
  Eigen::Matrix3d a;
  for (int k = 0; k < 3; ++k) {
    for (int r = 0; r < 3; ++r) a(r, k) = axes[static_cast<std::size_t>(3 * k + r)];
  }
  constexpr double kRoundingTolerance = 1e-2;
  if (!a.allFinite() || ((a.transpose() * a) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() >
                            kRoundingTolerance) {
    return InvalidArgument("obb.normalizedAxes: the three axes are not orthonormal");
  }
  if (a.determinant() < 0) a.col(2) = -a.col(2);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return (svd.matrixU() * svd.matrixV().transpose()).cast<float>().eval();
}

// One segGroup's object id and box; nullopt for a group without "obb".
StatusOr<std::optional<std::pair<std::int32_t, ObjectBox>>> ReadSegGroup(const Json& g) {
  if (!g.is_object()) return InvalidArgument("expected an object, found {}", json_io::TypeName(g));
  const char* id_key = g.contains("objectId") ? "objectId" : "id";
  if (!g.contains(id_key)) return InvalidArgument("no \"objectId\" or \"id\"");
  SGALIGN_ASSIGN_OR_RETURN(std::int32_t id, ToInt32Loose(g[id_key], id_key));
  if (!g.contains("obb")) return std::optional<std::pair<std::int32_t, ObjectBox>>();
  auto box = [&]() -> StatusOr<ObjectBox> {
    const Json& obb = g["obb"];
    if (!obb.is_object()) {
      return InvalidArgument("obb: expected an object, found {}", json_io::TypeName(obb));
    }
    for (const char* key : {"centroid", "axesLengths", "normalizedAxes"}) {
      if (!obb.contains(key)) return InvalidArgument("obb: no \"{}\"", key);
    }
    ObjectBox b;
    SGALIGN_ASSIGN_OR_RETURN(b.centre, json_io::ToVector3f(obb["centroid"], "obb.centroid"));
    SGALIGN_ASSIGN_OR_RETURN(b.size, json_io::ToVector3f(obb["axesLengths"], "obb.axesLengths"));
    if (!b.centre.allFinite() || !b.size.allFinite() || b.size.minCoeff() < 0.F) {
      return InvalidArgument("obb: centroid and axesLengths must be finite, lengths >= 0");
    }
    SGALIGN_ASSIGN_OR_RETURN(std::vector<float> axes,
                             json_io::ToFloats(obb["normalizedAxes"], 9, "obb.normalizedAxes"));
    SGALIGN_ASSIGN_OR_RETURN(b.rotation, BoxRotationFromAxes(axes));
    return b;
  }();
  if (!box.ok()) return box.status().WithContext(fmt::format("object {}", id));
  return std::optional(std::pair{id, *box});
}

OrderedJson StringList(const std::vector<std::string>& words) {
  OrderedJson list = OrderedJson::array();
  for (const std::string& w : words) list.push_back(w);
  return list;
}

Status WriteJson(const std::filesystem::path& file, const OrderedJson& doc) {
  return WriteFileAtomically(file,
                             doc.dump(2, ' ', false, OrderedJson::error_handler_t::replace) + "\n");
}

}  // namespace

Status WriteRScanObjectsJson(const std::filesystem::path& file,
                             const std::vector<SceneGraph>& scans) {
  OrderedJson list = OrderedJson::array();
  for (const SceneGraph& g : scans) {
    OrderedJson objects = OrderedJson::array();
    for (const SceneObject& o : g.objects) {
      OrderedJson attributes = OrderedJson::object();
      for (const auto& [kind, words] : o.attributes) attributes[kind] = StringList(words);
      objects.push_back(OrderedJson{{"id", std::to_string(o.id)},
                                    {"global_id", std::to_string(o.global_id)},
                                    {"label", o.label},
                                    {"nyu40", std::to_string(o.nyu40)},
                                    {"eigen13", std::to_string(o.eigen13)},
                                    {"rio27", std::to_string(o.rio27)},
                                    {"ply_color", o.ply_color},
                                    {"attributes", attributes},
                                    {"affordances", StringList(o.affordances)}});
    }
    list.push_back(OrderedJson{{"scan", g.scene_id}, {"objects", objects}});
  }
  return WriteJson(file, OrderedJson{{"scans", list}});
}

Status WriteRScanRelationshipsJson(const std::filesystem::path& file,
                                   const std::vector<SceneGraph>& scans) {
  OrderedJson list = OrderedJson::array();
  for (const SceneGraph& g : scans) {
    OrderedJson rels = OrderedJson::array();
    for (std::size_t i = 0; i < g.relationships.size(); ++i) {
      const Relationship& r = g.relationships[i];
      if (!IsValidPredicate(r.predicate)) {
        return InvalidArgument("{}: scan {}: relationship {} has predicate index {}", file.string(),
                               g.scene_id, i, r.predicate);
      }
      rels.push_back(
          OrderedJson::array({r.subject_id, r.object_id, r.predicate,
                              std::string(kPredicates[static_cast<std::size_t>(r.predicate)])}));
    }
    list.push_back(OrderedJson{{"scan", g.scene_id}, {"relationships", rels}});
  }
  return WriteJson(file, OrderedJson{{"scans", list}});
}

StatusOr<std::vector<SceneGraph>> LoadRScanScenes(
    const std::filesystem::path& objects_json, const std::filesystem::path& relationships_json,
    const std::function<std::filesystem::path(const std::string& scan_id)>& cloud_for_scan,
    const RScanLoadOptions& options) {
  std::vector<SceneGraph> graphs;
  try {
    SGALIGN_ASSIGN_OR_RETURN(Json objects_doc, ReadJsonFile(objects_json));
    auto parsed = ScansFromObjectsJson(objects_doc, options.limits);
    if (!parsed.ok()) return parsed.status().WithContext(objects_json.string());
    graphs = std::move(*parsed);
    if (!relationships_json.empty()) {
      SGALIGN_ASSIGN_OR_RETURN(Json rel_doc, ReadJsonFile(relationships_json));
      SGALIGN_RETURN_IF_ERROR(AttachRelationships(rel_doc, graphs, options.limits)
                                  .WithContext(relationships_json.string()));
    }
  } catch (const Json::exception& e) {  // not expected: every access is type-checked first
    return InvalidArgument("{}: malformed 3DSSG JSON: {}", objects_json.string(), e.what());
  }
  for (SceneGraph& g : graphs) {
    const std::filesystem::path cloud_file = cloud_for_scan(g.scene_id);
    if (cloud_file.empty()) {  // a graph only
      SGALIGN_RETURN_IF_ERROR(
          ValidateSceneGraph(g, options.limits).WithContext(objects_json.string()));
      continue;
    }
    std::error_code ec;
    if (!std::filesystem::exists(cloud_file, ec)) {
      return NotFound("scan {}: cloud file {} does not exist", g.scene_id, cloud_file.string());
    }
    SGALIGN_ASSIGN_OR_RETURN(LabelledCloud cloud, ReadScanCloud(cloud_file));
    if (cloud.size() > options.limits.max_total_points) {
      return ResourceExhausted("{}: {} points exceed the limit of {}", cloud_file.string(),
                               cloud.size(), options.limits.max_total_points);
    }
    AttachCloud(std::move(cloud), options.keep_scan_cloud, g);
    SGALIGN_RETURN_IF_ERROR(
        ValidateSceneGraph(g, options.limits).WithContext(objects_json.string()));
  }
  return graphs;
}

StatusOr<std::map<std::int32_t, ObjectBox>> ReadRScanSemsegBoxes(
    const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(Json doc, ReadJsonFile(file));
  auto read = [&doc]() -> StatusOr<std::map<std::int32_t, ObjectBox>> {
    if (!doc.is_object() || !doc.contains("segGroups") || !doc["segGroups"].is_array()) {
      return InvalidArgument("expected {{\"segGroups\": [...]}}");
    }
    const Json& groups = doc["segGroups"];
    std::map<std::int32_t, ObjectBox> boxes;
    for (std::size_t i = 0; i < groups.size(); ++i) {
      auto group = ReadSegGroup(groups[i]);
      if (!group.ok()) return group.status().WithContext(fmt::format("segGroups[{}]", i));
      if (!*group) continue;
      if (!boxes.emplace((*group)->first, (*group)->second).second) {
        return InvalidArgument("segGroups[{}]: object {} has a box already", i, (*group)->first);
      }
    }
    return boxes;
  };
  try {
    auto boxes = read();
    if (!boxes.ok()) return boxes.status().WithContext(file.string());
    return boxes;
  } catch (const Json::exception& e) {  // not expected: every access is type-checked first
    return InvalidArgument("{}: malformed semseg JSON: {}", file.string(), e.what());
  }
}

std::filesystem::path RScanCloudPath(const std::filesystem::path& scans_root,
                                     const std::string& scan_id) {
  const std::filesystem::path folder = scans_root / scan_id;
  const std::filesystem::path ply = folder / kRScanLabelledMeshFile;
  std::error_code ec;
  if (std::filesystem::exists(ply, ec)) return ply;
  const std::filesystem::path npy = folder / kSubscanDumpFile;
  if (std::filesystem::exists(npy, ec)) return npy;
  return ply;
}

StatusOr<std::vector<SceneGraph>> LoadRScanRoot(const std::filesystem::path& objects_json,
                                                const std::filesystem::path& relationships_json,
                                                const std::filesystem::path& scans_root,
                                                const RScanLoadOptions& options) {
  return LoadRScanScenes(
      objects_json, relationships_json,
      [&scans_root](const std::string& scan) { return RScanCloudPath(scans_root, scan); }, options);
}

}  // namespace sgalign

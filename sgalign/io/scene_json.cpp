#include "sgalign/io/scene_json.h"

#include <cmath>
#include <iterator>
#include <set>
#include <unordered_set>

#include <fmt/format.h>

#include "sgalign/core/predicates.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/json_util.h"
#include "sgalign/io/scene_json_document.h"

namespace sgalign {
namespace {

using json_io::Json;
using json_io::ToInt32;
using json_io::ToString;
using json_io::ToStringList;

// Rejects keys outside `allowed`, naming the first one found.
Status CheckKeys(const Json& j, std::initializer_list<std::string_view> allowed,
                 std::string_view where) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (std::string_view a : allowed) known = known || it.key() == a;
    if (!known) return InvalidArgument("{}: unknown key \"{}\"", where, it.key());
  }
  return Status::Ok();
}

StatusOr<std::vector<Eigen::Vector3f>> ReadXyz(const Json& j, std::size_t max_points) {
  if (!j.is_array()) {
    return InvalidArgument("xyz: expected an array, found {}", json_io::TypeName(j));
  }
  if (j.size() % 3 != 0) {
    return InvalidArgument("xyz: {} numbers is not a whole number of points", j.size());
  }
  if (j.size() / 3 > max_points) {
    return ResourceExhausted("xyz: {} points exceed the limit of {}", j.size() / 3, max_points);
  }
  std::vector<Eigen::Vector3f> xyz(j.size() / 3);
  for (std::size_t i = 0; i < j.size(); ++i) {
    const Json& v = j[i];
    if (!v.is_number()) {
      return InvalidArgument("xyz: coordinate {} of point {} is {}, not a number", i % 3, i / 3,
                             json_io::TypeName(v));
    }
    xyz[i / 3][static_cast<int>(i % 3)] = static_cast<float>(v.get<double>());
  }
  return xyz;
}

StatusOr<std::vector<Rgb>> ReadRgb(const Json& j, std::size_t num_points) {
  if (!j.is_array()) {
    return InvalidArgument("rgb: expected an array, found {}", json_io::TypeName(j));
  }
  if (j.size() != 3 * num_points) {
    return InvalidArgument("rgb: {} values for {} points (3 per point expected)", j.size(),
                           num_points);
  }
  std::vector<Rgb> rgb(num_points);
  for (std::size_t i = 0; i < j.size(); ++i) {
    const Json& v = j[i];
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0 || v.get<std::int64_t>() > 255) {
      return InvalidArgument("rgb: value {} of point {} is not an integer in 0..255", i % 3, i / 3);
    }
    rgb[i / 3][i % 3] = static_cast<std::uint8_t>(v.get<std::int64_t>());
  }
  return rgb;
}

StatusOr<AttributeMap> ReadAttributes(const Json& j) {
  if (!j.is_object()) {
    return InvalidArgument("attributes: expected an object of word lists, found {}",
                           json_io::TypeName(j));
  }
  AttributeMap attributes;
  for (auto it = j.begin(); it != j.end(); ++it) {
    SGALIGN_ASSIGN_OR_RETURN(attributes[it.key()],
                             ToStringList(it.value(), "attributes." + it.key()));
  }
  return attributes;
}

// {"centre": [x, y, z], "size": [sx, sy, sz], "rotation": [9 numbers, row by row]}; rotation
// optional (identity). ValidateSceneGraph checks the values.
StatusOr<ObjectBox> ReadBox(const Json& j) {
  if (!j.is_object()) {
    return InvalidArgument("box: expected an object, found {}", json_io::TypeName(j));
  }
  SGALIGN_RETURN_IF_ERROR(CheckKeys(j, {"centre", "size", "rotation"}, "box"));
  if (!j.contains("centre") || !j.contains("size")) {
    return InvalidArgument("box: needs \"centre\" and \"size\"");
  }
  ObjectBox box;
  SGALIGN_ASSIGN_OR_RETURN(box.centre, json_io::ToVector3f(j["centre"], "box.centre"));
  SGALIGN_ASSIGN_OR_RETURN(box.size, json_io::ToVector3f(j["size"], "box.size"));
  if (j.contains("rotation")) {
    SGALIGN_ASSIGN_OR_RETURN(box.rotation,
                             json_io::ToMatrix3fRowMajor(j["rotation"], "box.rotation"));
  }
  return box;
}

StatusOr<SceneObject> ReadObject(const Json& j, const ValidationLimits& limits) {
  if (!j.is_object()) return InvalidArgument("expected an object, found {}", json_io::TypeName(j));
  SGALIGN_RETURN_IF_ERROR(
      CheckKeys(j,
                {"id", "label", "attributes", "xyz", "rgb", "centroid", "box", "global_id", "nyu40",
                 "eigen13", "rio27", "ply_color", "affordances"},
                "object"));
  SceneObject o;
  if (!j.contains("id")) return InvalidArgument("object without \"id\"");
  SGALIGN_ASSIGN_OR_RETURN(o.id, ToInt32(j["id"], "id"));
  const std::string where = fmt::format("object {}", o.id);
  auto in_object = [&where](const Status& s) { return s.WithContext(where); };
  if (!j.contains("label")) return InvalidArgument("{}: no \"label\"", where);
  auto label = ToString(j["label"], "label");
  if (!label.ok()) return in_object(label.status());
  o.label = std::move(*label);
  if (j.contains("attributes")) {
    auto attributes = ReadAttributes(j["attributes"]);
    if (!attributes.ok()) return in_object(attributes.status());
    o.attributes = std::move(*attributes);
  }
  if (j.contains("xyz")) {
    auto xyz = ReadXyz(j["xyz"], limits.max_points_per_object);
    if (!xyz.ok()) return in_object(xyz.status());
    o.points.xyz = std::move(*xyz);
  }
  if (j.contains("rgb")) {
    auto rgb = ReadRgb(j["rgb"], o.points.size());
    if (!rgb.ok()) return in_object(rgb.status());
    o.points.rgb = std::move(*rgb);
  }
  if (j.contains("centroid")) {
    auto centroid = json_io::ToVector3f(j["centroid"], "centroid");
    if (!centroid.ok()) return in_object(centroid.status());
    o.centroid = *centroid;
  }
  if (j.contains("box")) {
    auto box = ReadBox(j["box"]);
    if (!box.ok()) return in_object(box.status());
    o.box = *box;
  }
  for (auto [key, field] : {std::pair{"global_id", &o.global_id}, std::pair{"nyu40", &o.nyu40},
                            std::pair{"eigen13", &o.eigen13}, std::pair{"rio27", &o.rio27}}) {
    if (!j.contains(key)) continue;
    auto v = ToInt32(j[key], key);
    if (!v.ok()) return in_object(v.status());
    *field = *v;
  }
  if (j.contains("ply_color")) {
    auto colour = ToString(j["ply_color"], "ply_color");
    if (!colour.ok()) return in_object(colour.status());
    o.ply_color = std::move(*colour);
  }
  if (j.contains("affordances")) {
    auto affordances = ToStringList(j["affordances"], "affordances");
    if (!affordances.ok()) return in_object(affordances.status());
    o.affordances = std::move(*affordances);
  }
  return o;
}

StatusOr<Relationship> ReadRelationship(const Json& j) {
  if (!j.is_array() || j.size() != 3) {
    return InvalidArgument(
        "expected [subject, object, predicate], found {}",
        j.is_array() ? fmt::format("an array of {}", j.size()) : std::string(json_io::TypeName(j)));
  }
  Relationship r;
  SGALIGN_ASSIGN_OR_RETURN(r.subject_id, ToInt32(j[0], "subject"));
  SGALIGN_ASSIGN_OR_RETURN(r.object_id, ToInt32(j[1], "object"));
  if (j[2].is_string()) {
    const std::string name = j[2].get<std::string>();
    const auto index = PredicateIndex(name);
    if (!index) return InvalidArgument("unknown predicate \"{}\"", name);
    r.predicate = *index;
  } else {
    SGALIGN_ASSIGN_OR_RETURN(r.predicate, ToInt32(j[2], "predicate"));
    if (!IsValidPredicate(r.predicate)) {
      return InvalidArgument("predicate index {} is outside 0..{}", r.predicate,
                             kNumPredicates - 1);
    }
  }
  return r;
}

StatusOr<ScanCloud> ReadScanCloud(const Json& j, const ValidationLimits& limits) {
  if (!j.is_object()) return InvalidArgument("expected an object, found {}", json_io::TypeName(j));
  SGALIGN_RETURN_IF_ERROR(CheckKeys(j, {"xyz", "rgb", "object_ids"}, "scan_cloud"));
  ScanCloud cloud;
  if (!j.contains("xyz")) return InvalidArgument("no \"xyz\"");
  SGALIGN_ASSIGN_OR_RETURN(cloud.points.xyz, ReadXyz(j["xyz"], limits.max_total_points));
  if (j.contains("rgb")) {
    SGALIGN_ASSIGN_OR_RETURN(cloud.points.rgb, ReadRgb(j["rgb"], cloud.points.size()));
  }
  if (j.contains("object_ids")) {
    const Json& ids = j["object_ids"];
    if (!ids.is_array() || ids.size() != cloud.points.size()) {
      return InvalidArgument("object_ids: expected an array of {} ids (one per point)",
                             cloud.points.size());
    }
    cloud.object_ids.reserve(ids.size());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      SGALIGN_ASSIGN_OR_RETURN(std::int32_t id, ToInt32(ids[i], fmt::format("object_ids[{}]", i)));
      cloud.object_ids.push_back(id);
    }
  }
  return cloud;
}

StatusOr<SceneGraph> ReadSceneBody(const Json& j, bool top_level, const ValidationLimits& limits,
                                   SceneGraph& g);

// Reads one scene; errors name the scene when it has an id.
StatusOr<SceneGraph> ReadScene(const Json& j, bool top_level, const ValidationLimits& limits) {
  SceneGraph g;
  auto scene = ReadSceneBody(j, top_level, limits, g);
  if (!scene.ok() && !g.scene_id.empty()) return scene.status().WithContext("scene " + g.scene_id);
  return scene;
}

StatusOr<SceneGraph> ReadSceneBody(const Json& j, bool top_level, const ValidationLimits& limits,
                                   SceneGraph& g) {
  if (!j.is_object()) return InvalidArgument("expected an object, found {}", json_io::TypeName(j));
  if (top_level) {
    SGALIGN_RETURN_IF_ERROR(CheckKeys(
        j, {"format", "version", "scene_id", "objects", "relationships", "scan_cloud"}, "scene"));
  } else {
    SGALIGN_RETURN_IF_ERROR(
        CheckKeys(j, {"scene_id", "objects", "relationships", "scan_cloud"}, "scene"));
  }
  if (j.contains("scene_id")) {
    SGALIGN_ASSIGN_OR_RETURN(g.scene_id, ToString(j["scene_id"], "scene_id"));
  }
  if (!j.contains("objects") || !j["objects"].is_array()) {
    return InvalidArgument("\"objects\" must be an array");
  }
  const Json& objects = j["objects"];
  if (objects.size() > limits.max_objects) {
    return ResourceExhausted("{} objects exceed the limit of {}", objects.size(),
                             limits.max_objects);
  }
  g.objects.reserve(objects.size());
  for (std::size_t i = 0; i < objects.size(); ++i) {
    auto o = ReadObject(objects[i], limits);
    if (!o.ok()) return o.status().WithContext(fmt::format("objects[{}]", i));
    g.objects.push_back(std::move(*o));
  }
  if (j.contains("relationships")) {
    const Json& rels = j["relationships"];
    if (!rels.is_array()) return InvalidArgument("\"relationships\" must be an array");
    if (rels.size() > limits.max_relationships) {
      return ResourceExhausted("{} relationships exceed the limit of {}", rels.size(),
                               limits.max_relationships);
    }
    g.relationships.reserve(rels.size());
    for (std::size_t i = 0; i < rels.size(); ++i) {
      auto r = ReadRelationship(rels[i]);
      if (!r.ok()) return r.status().WithContext(fmt::format("relationships[{}]", i));
      g.relationships.push_back(*r);
    }
  }
  if (j.contains("scan_cloud")) {
    auto cloud = ReadScanCloud(j["scan_cloud"], limits);
    if (!cloud.ok()) return cloud.status().WithContext("scan_cloud");
    g.scan_cloud = std::move(*cloud);
  }
  return std::move(g);
}

Status CheckFormat(const Json& j) {
  if (j.contains("format")) {
    if (!j["format"].is_string() || j["format"].get<std::string>() != kSceneGraphFormatName) {
      return InvalidArgument("\"format\" must be \"{}\"", kSceneGraphFormatName);
    }
  }
  if (j.contains("version")) {
    if (!j["version"].is_number_integer()) return InvalidArgument("\"version\" must be an integer");
    const auto version = j["version"].get<std::int64_t>();
    if (version != kSceneGraphFormatVersion) {
      return Unimplemented("{} version {} is not supported (this build reads version {})",
                           kSceneGraphFormatName, version, kSceneGraphFormatVersion);
    }
  }
  return Status::Ok();
}

StatusOr<std::vector<SceneGraph>> ParseDocument(const Json& doc, const ValidationLimits& limits) {
  if (!doc.is_object()) {
    return InvalidArgument("expected a scene object or a scene collection, found {}",
                           json_io::TypeName(doc));
  }
  SGALIGN_RETURN_IF_ERROR(CheckFormat(doc));
  std::vector<SceneGraph> scenes;
  if (doc.contains("scenes")) {
    SGALIGN_RETURN_IF_ERROR(CheckKeys(doc, {"format", "version", "scenes"}, "scene collection"));
    const Json& list = doc["scenes"];
    if (!list.is_array()) return InvalidArgument("\"scenes\" must be an array");
    scenes.reserve(list.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      auto scene = ReadScene(list[i], false, limits);
      if (!scene.ok()) return scene.status().WithContext(fmt::format("scenes[{}]", i));
      scenes.push_back(std::move(*scene));
    }
  } else {
    auto scene = ReadScene(doc, true, limits);
    if (!scene.ok()) return scene.status();
    scenes.push_back(std::move(*scene));
  }
  std::unordered_set<std::string> ids;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    const SceneGraph& g = scenes[i];
    if (!g.scene_id.empty() && !ids.insert(g.scene_id).second) {
      return InvalidArgument("scenes[{}]: duplicate scene id \"{}\"", i, g.scene_id);
    }
    Status valid = ValidateSceneGraph(g, limits);
    if (!valid.ok()) {
      return scenes.size() > 1 ? valid.WithContext(fmt::format("scenes[{}]", i)) : valid;
    }
  }
  return scenes;
}

// ---------------------------------------------------------------------------------------------
// Writing

void AppendFloat(std::string* out, float v) {
  if (std::isfinite(v)) {
    fmt::format_to(std::back_inserter(*out), "{}", v);
  } else {
    out->append("null");
  }
}

void AppendXyz(std::string* out, const std::vector<Eigen::Vector3f>& xyz) {
  out->push_back('[');
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    if (i > 0) out->push_back(',');
    AppendFloat(out, xyz[i].x());
    out->push_back(',');
    AppendFloat(out, xyz[i].y());
    out->push_back(',');
    AppendFloat(out, xyz[i].z());
  }
  out->push_back(']');
}

void AppendRgb(std::string* out, const std::vector<Rgb>& rgb) {
  out->push_back('[');
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    fmt::format_to(std::back_inserter(*out), "{}{},{},{}", i > 0 ? "," : "", rgb[i][0], rgb[i][1],
                   rgb[i][2]);
  }
  out->push_back(']');
}

void AppendVec3(std::string* out, const Eigen::Vector3f& v) {
  out->push_back('[');
  AppendFloat(out, v.x());
  out->append(", ");
  AppendFloat(out, v.y());
  out->append(", ");
  AppendFloat(out, v.z());
  out->push_back(']');
}

void AppendBox(std::string* out, const ObjectBox& box) {
  out->append("{\"centre\": ");
  AppendVec3(out, box.centre);
  out->append(", \"size\": ");
  AppendVec3(out, box.size);
  if (box.rotation != Eigen::Matrix3f::Identity()) {
    out->append(", \"rotation\": [");
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        if (r + c > 0) out->append(", ");
        AppendFloat(out, box.rotation(r, c));
      }
    }
    out->push_back(']');
  }
  out->push_back('}');
}

void AppendStringList(std::string* out, const std::vector<std::string>& words) {
  out->push_back('[');
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) out->append(", ");
    out->append(json_io::Quote(words[i]));
  }
  out->push_back(']');
}

void AppendObject(std::string* out, const SceneObject& o) {
  auto it = std::back_inserter(*out);
  fmt::format_to(it, "        {{\n          \"id\": {},\n          \"label\": {}", o.id,
                 json_io::Quote(o.label));
  if (!o.attributes.empty()) {
    out->append(",\n          \"attributes\": {");
    bool first = true;
    for (const auto& [kind, words] : o.attributes) {
      out->append(first ? "" : ", ");
      first = false;
      out->append(json_io::Quote(kind));
      out->append(": ");
      AppendStringList(out, words);
    }
    out->push_back('}');
  }
  for (auto [key, value] : {std::pair{"global_id", o.global_id}, std::pair{"nyu40", o.nyu40},
                            std::pair{"eigen13", o.eigen13}, std::pair{"rio27", o.rio27}}) {
    if (value != 0) fmt::format_to(it, ",\n          \"{}\": {}", key, value);
  }
  if (!o.ply_color.empty()) {
    fmt::format_to(it, ",\n          \"ply_color\": {}", json_io::Quote(o.ply_color));
  }
  if (!o.affordances.empty()) {
    out->append(",\n          \"affordances\": ");
    AppendStringList(out, o.affordances);
  }
  if (o.centroid) {
    out->append(",\n          \"centroid\": ");
    AppendVec3(out, *o.centroid);
  }
  if (o.box) {
    out->append(",\n          \"box\": ");
    AppendBox(out, *o.box);
  }
  if (!o.points.empty()) {
    out->append(",\n          \"xyz\": ");
    AppendXyz(out, o.points.xyz);
  }
  if (o.points.has_color()) {
    out->append(",\n          \"rgb\": ");
    AppendRgb(out, o.points.rgb);
  }
  out->append("\n        }");
}

void AppendScene(std::string* out, const SceneGraph& g) {
  auto it = std::back_inserter(*out);
  fmt::format_to(it, "    {{\n      \"scene_id\": {},\n      \"objects\": [",
                 json_io::Quote(g.scene_id));
  for (std::size_t i = 0; i < g.objects.size(); ++i) {
    out->append(i > 0 ? ",\n" : "\n");
    AppendObject(out, g.objects[i]);
  }
  out->append(g.objects.empty() ? "],\n" : "\n      ],\n");
  out->append("      \"relationships\": [");
  for (std::size_t i = 0; i < g.relationships.size(); ++i) {
    const Relationship& r = g.relationships[i];
    fmt::format_to(it, "{}\n        [{}, {}, ", i > 0 ? "," : "", r.subject_id, r.object_id);
    if (IsValidPredicate(r.predicate)) {
      out->append(json_io::Quote(kPredicates[static_cast<std::size_t>(r.predicate)]));
    } else {
      fmt::format_to(it, "{}", r.predicate);  // the reader rejects it, as it should
    }
    out->push_back(']');
  }
  out->append(g.relationships.empty() ? "]" : "\n      ]");
  if (g.scan_cloud) {
    out->append(",\n      \"scan_cloud\": {\n        \"xyz\": ");
    AppendXyz(out, g.scan_cloud->points.xyz);
    if (g.scan_cloud->points.has_color()) {
      out->append(",\n        \"rgb\": ");
      AppendRgb(out, g.scan_cloud->points.rgb);
    }
    if (!g.scan_cloud->object_ids.empty()) {
      fmt::format_to(it, ",\n        \"object_ids\": [{}]",
                     fmt::join(g.scan_cloud->object_ids, ","));
    }
    out->append("\n      }");
  }
  out->append("\n    }");
}

Status CheckWritable(const SceneGraph& g) {
  auto finite = [](const std::vector<Eigen::Vector3f>& xyz) {
    for (const Eigen::Vector3f& p : xyz) {
      if (!p.allFinite()) return false;
    }
    return true;
  };
  const std::string scene = g.scene_id.empty() ? "<unnamed scene>" : g.scene_id;
  for (const SceneObject& o : g.objects) {
    const bool placement_finite =
        (!o.centroid || o.centroid->allFinite()) &&
        (!o.box ||
         (o.box->centre.allFinite() && o.box->size.allFinite() && o.box->rotation.allFinite()));
    if (!finite(o.points.xyz) || !placement_finite) {
      return InvalidArgument("scene {}: object {} has a non-finite coordinate", scene, o.id);
    }
  }
  if (g.scan_cloud && !finite(g.scan_cloud->points.xyz)) {
    return InvalidArgument("scene {}: the scan cloud has a non-finite coordinate", scene);
  }
  for (std::size_t i = 0; i < g.relationships.size(); ++i) {
    if (!IsValidPredicate(g.relationships[i].predicate)) {
      return InvalidArgument("scene {}: relationship {} has predicate index {}", scene, i,
                             g.relationships[i].predicate);
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<std::vector<SceneGraph>> SceneGraphsFromJsonDocument(const nlohmann::json& doc,
                                                              const ValidationLimits& limits) {
  try {
    return ParseDocument(doc, limits);
  } catch (const Json::exception& e) {  // not expected: every access is type-checked first
    return InvalidArgument("malformed scene graph JSON: {}", e.what());
  }
}

StatusOr<std::vector<SceneGraph>> ParseSceneGraphJson(std::string_view text,
                                                      const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(Json doc, json_io::ParseJson(text));
  return SceneGraphsFromJsonDocument(doc, limits);
}

StatusOr<std::vector<SceneGraph>> ReadSceneGraphJson(const std::filesystem::path& file,
                                                     const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(file));
  auto scenes = ParseSceneGraphJson(text, limits);
  if (!scenes.ok()) return scenes.status().WithContext(file.string());
  return scenes;
}

std::string SceneGraphsToJson(const std::vector<SceneGraph>& scenes) {
  std::string out;
  std::size_t points = 0;
  for (const SceneGraph& g : scenes) {
    points += g.TotalObjectPoints() + (g.scan_cloud ? g.scan_cloud->points.size() : 0);
  }
  out.reserve(1024 + points * 40);
  fmt::format_to(std::back_inserter(out),
                 "{{\n  \"format\": \"{}\",\n  \"version\": {},\n  \"scenes\": [",
                 kSceneGraphFormatName, kSceneGraphFormatVersion);
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    out.append(i > 0 ? ",\n" : "\n");
    AppendScene(&out, scenes[i]);
  }
  out.append(scenes.empty() ? "]\n}\n" : "\n  ]\n}\n");
  return out;
}

Status WriteSceneGraphJson(const std::filesystem::path& file,
                           const std::vector<SceneGraph>& scenes) {
  for (const SceneGraph& g : scenes) {
    SGALIGN_RETURN_IF_ERROR(CheckWritable(g).WithContext(file.string()));
  }
  return WriteFileAtomically(file, SceneGraphsToJson(scenes));
}

}  // namespace sgalign

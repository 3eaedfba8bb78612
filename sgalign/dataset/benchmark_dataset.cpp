#include "sgalign/dataset/benchmark_dataset.h"

#include <algorithm>
#include <set>
#include <unordered_set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sgalign/io/file_io.h"
#include "sgalign/io/rscan.h"

namespace sgalign {
namespace {

// "<scan>_<k>" -> "<scan>" (an id without '_' is its own scan).
std::string ScanOfSubscene(const std::string& id) {
  const auto cut = id.rfind('_');
  return cut == std::string::npos ? id : id.substr(0, cut);
}

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr std::array<std::string_view, 7> kSetNames = {
    "gt", "rel_removed", "obj_removed", "rel_obj_removed", "wrong_labels", "wrong_labels_rels",
    "predicted"};

StatusOr<Json> ReadJson(const fs::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(file));
  Json doc = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return InvalidArgument("{}: not valid JSON", file.string());
  return doc;
}

StatusOr<Eigen::Matrix4f> ReadMatrix(const Json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 16) return InvalidArgument("{}: expected 16 numbers (row-major 4x4)", where);
  Eigen::Matrix4f m;
  for (int k = 0; k < 16; ++k) {
    const Json& v = j[static_cast<std::size_t>(k)];
    if (!v.is_number()) return InvalidArgument("{}: entry {} is not a number", where, k);
    m(k / 4, k % 4) = static_cast<float>(v.get<double>());
  }
  if (!m.allFinite()) return InvalidArgument("{}: non-finite entry", where);
  return m;
}

StatusOr<std::vector<std::int32_t>> ReadIds(const Json& j, const std::string& where) {
  if (!j.is_array()) return InvalidArgument("{}: expected a list of ids", where);
  std::vector<std::int32_t> ids;
  ids.reserve(j.size());
  for (const Json& v : j) {
    if (!v.is_number_integer()) return InvalidArgument("{}: ids must be integers", where);
    const auto x = v.get<std::int64_t>();
    if (x < INT32_MIN || x > INT32_MAX) return InvalidArgument("{}: id {} out of range", where, x);
    ids.push_back(static_cast<std::int32_t>(x));
  }
  return ids;
}

bool ValidSplit(std::string_view split) { return split == "train" || split == "val" || split == "test"; }

// Keeps the anchors that are objects of both graphs; false when none is left.
bool FilterAnchors(SubscenePair& pair, const SceneGraph& src, const SceneGraph& ref) {
  std::unordered_set<std::int32_t> in_src, in_ref;
  for (const auto& o : src.objects) in_src.insert(o.id);
  for (const auto& o : ref.objects) in_ref.insert(o.id);
  std::erase_if(pair.anchor_ids, [&](std::int32_t id) { return !in_src.count(id) || !in_ref.count(id); });
  return !pair.anchor_ids.empty();
}

}  // namespace

std::string_view GraphSetName(GraphSet set) { return kSetNames[static_cast<std::size_t>(set)]; }

StatusOr<GraphSet> GraphSetFromName(std::string_view name) {
  for (std::size_t i = 0; i < kSetNames.size(); ++i) {
    if (kSetNames[i] == name) return static_cast<GraphSet>(i);
  }
  return InvalidArgument("unknown graph set \"{}\" (gt, rel_removed, obj_removed, rel_obj_removed, "
                         "wrong_labels, wrong_labels_rels, predicted)", name);
}

StatusOr<std::vector<std::string>> ReadIdList(const fs::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(file));
  std::vector<std::string> ids;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    if (!line.empty()) ids.push_back(std::move(line));
    start = end + 1;
  }
  return ids;
}

StatusOr<std::vector<SubscenePair>> ReadPairFile(const fs::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(Json doc, ReadJson(file));
  if (!doc.is_array()) return InvalidArgument("{}: expected a list of pairs", file.string());
  std::vector<SubscenePair> pairs;
  pairs.reserve(doc.size());
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const Json& e = doc[i];
    const std::string where = fmt::format("{}: pair {}", file.string(), i);
    if (!e.is_object() || !e.contains("src") || !e.contains("ref") || !e["src"].is_string() ||
        !e["ref"].is_string()) {
      return InvalidArgument("{}: expected {{\"src\": id, \"ref\": id, ...}}", where);
    }
    SubscenePair p;
    p.src_id = e["src"].get<std::string>();
    p.ref_id = e["ref"].get<std::string>();
    if (e.contains("overlap")) {
      if (!e["overlap"].is_number()) return InvalidArgument("{}: overlap is not a number", where);
      p.overlap = e["overlap"].get<double>();
      if (!(p.overlap >= 0.0 && p.overlap <= 1.0)) return InvalidArgument("{}: overlap {} outside [0, 1]", where, p.overlap);
    }
    if (e.contains("anchorIds")) {
      SGALIGN_ASSIGN_OR_RETURN(p.anchor_ids, ReadIds(e["anchorIds"], where + ": anchorIds"));
    }
    pairs.push_back(std::move(p));
  }
  return pairs;
}

std::string RoomOf(const BenchmarkSplit& split, const std::string& subscene_id) {
  const auto it = split.rooms.find(subscene_id);
  return it != split.rooms.end() ? it->second : ScanOfSubscene(subscene_id);
}

StatusOr<BenchmarkSplit> LoadBenchmarkSplit(const fs::path& root, std::string_view split, GraphSet set,
                                            const BenchmarkLoadOptions& options) {
  if (!ValidSplit(split)) return InvalidArgument("unknown split \"{}\" (train, val, test)", split);
  const fs::path sub = root / "subscenes";
  const std::string s(split);
  if (set != GraphSet::kGroundTruth && split == "train") {
    return NotFound("{}: the {} graphs exist for the validation and test splits only", root.string(),
                    GraphSetName(set));
  }
  fs::path objects = sub / ("objects_" + s + ".json");
  fs::path relationships = sub / ("relationships_" + s + ".json");
  fs::path clouds = sub / "scenes";
  fs::path anchors = sub / ("anchors_" + s + ".json");
  if (set == GraphSet::kPredicted) {
    objects = sub / "predicted" / "objects.json";
    relationships = sub / "predicted" / "relationships.json";
    clouds = sub / "predicted" / "scenes";
    anchors = sub / "predicted" / ("anchors_" + s + ".json");
  } else if (set != GraphSet::kGroundTruth) {
    const fs::path dir = sub / "noise" / std::string(GraphSetName(set));
    objects = dir / "objects.json";
    relationships = dir / "relationships.json";
  }
  SGALIGN_ASSIGN_OR_RETURN(std::vector<std::string> ids, ReadIdList(sub / (s + "_subscenes.txt")));
  RScanLoadOptions load;
  load.keep_scan_cloud = options.keep_scan_cloud;
  SGALIGN_ASSIGN_OR_RETURN(
      std::vector<SceneGraph> graphs,
      LoadRScanScenes(objects, relationships,
                      [&clouds](const std::string& id) { return clouds / id / std::string(kSubscanDumpFile); },
                      load));
  BenchmarkSplit out;
  out.split = s;
  std::unordered_map<std::string, std::size_t> loaded;
  for (std::size_t i = 0; i < graphs.size(); ++i) loaded[graphs[i].scene_id] = i;
  out.subscenes.reserve(ids.size());
  for (const std::string& id : ids) {
    auto it = loaded.find(id);
    if (it == loaded.end()) {
      return InvalidArgument("{}: sub-scene {} of the {} split is missing", objects.string(), id, s);
    }
    out.index[id] = out.subscenes.size();
    out.subscenes.push_back(std::move(graphs[it->second]));
  }
  std::error_code index_ec;
  if (fs::exists(root / "3RScan" / "3RScan.json", index_ec)) {
    SGALIGN_ASSIGN_OR_RETURN(const std::vector<ScanIndexEntry> index, LoadScanIndex(root));
    std::unordered_map<std::string, std::string> room_of_scan;
    for (const ScanIndexEntry& e : index) {
      room_of_scan[e.reference_id] = e.reference_id;
      for (const RescanInfo& r : e.rescans) room_of_scan[r.scan_id] = e.reference_id;
    }
    for (const std::string& id : ids) {
      const auto it = room_of_scan.find(ScanOfSubscene(id));
      if (it != room_of_scan.end()) out.rooms[id] = it->second;
    }
  }
  SGALIGN_ASSIGN_OR_RETURN(out.pairs, ReadPairFile(anchors));
  for (const SubscenePair& p : out.pairs) {
    if (!out.index.count(p.src_id) || !out.index.count(p.ref_id)) {
      return InvalidArgument("{}: pair {} / {} names a sub-scene outside the {} split", anchors.string(),
                             p.src_id, p.ref_id, s);
    }
  }
  std::erase_if(out.pairs, [&](SubscenePair& p) {
    return !FilterAnchors(p, out.subscenes[out.index.at(p.src_id)], out.subscenes[out.index.at(p.ref_id)]);
  });
  const fs::path non_overlapping = sub / ("nonoverlapping_" + s + ".json");
  std::error_code ec;
  if (fs::exists(non_overlapping, ec)) {
    SGALIGN_ASSIGN_OR_RETURN(out.non_overlapping_pairs, ReadPairFile(non_overlapping));
    for (const SubscenePair& p : out.non_overlapping_pairs) {
      if (!out.index.count(p.src_id) || !out.index.count(p.ref_id)) {
        return InvalidArgument("{}: pair {} / {} names a sub-scene outside the {} split",
                               non_overlapping.string(), p.src_id, p.ref_id, s);
      }
    }
  }
  const fs::path moved = sub / "moved_transforms.json";
  SGALIGN_ASSIGN_OR_RETURN(Json doc, ReadJson(moved));
  if (!doc.is_object()) return InvalidArgument("{}: expected {{id: [16 numbers]}}", moved.string());
  for (const auto& [id, position] : out.index) {
    (void)position;
    if (!doc.contains(id)) return InvalidArgument("{}: no transform for sub-scene {}", moved.string(), id);
    SGALIGN_ASSIGN_OR_RETURN(out.moved_transforms[id], ReadMatrix(doc[id], moved.string() + ": " + id));
  }
  return out;
}

SceneGraph TransformedSceneGraph(const SceneGraph& graph, const Eigen::Matrix4f& transform) {
  SceneGraph out = graph;
  out.content_key = 0;  // another content
  const Eigen::Matrix3f r = transform.topLeftCorner<3, 3>();
  const Eigen::Vector3f t = transform.topRightCorner<3, 1>();
  for (SceneObject& o : out.objects) {
    for (Eigen::Vector3f& p : o.points.xyz) p = r * p + t;
  }
  if (out.scan_cloud) {
    for (Eigen::Vector3f& p : out.scan_cloud->points.xyz) p = r * p + t;
  }
  return out;
}

StatusOr<std::vector<SceneGraph>> LoadBenchmarkScans(const fs::path& root, std::string_view split,
                                                     const BenchmarkLoadOptions& options) {
  if (!ValidSplit(split)) return InvalidArgument("unknown split \"{}\" (train, val, test)", split);
  const std::string s(split);
  SGALIGN_ASSIGN_OR_RETURN(std::vector<std::string> ids, ReadIdList(root / "splits" / (s + "_scans.txt")));
  RScanLoadOptions load;
  load.keep_scan_cloud = options.keep_scan_cloud;
  const fs::path scans_root = root / "3RScan";
  SGALIGN_ASSIGN_OR_RETURN(
      std::vector<SceneGraph> graphs,
      LoadRScanRoot(root / "3DSSG" / ("objects_" + s + ".json"), root / "3DSSG" / ("relationships_" + s + ".json"),
                    scans_root, load));
  std::unordered_map<std::string, std::size_t> loaded;
  for (std::size_t i = 0; i < graphs.size(); ++i) loaded[graphs[i].scene_id] = i;
  std::vector<SceneGraph> out;
  out.reserve(ids.size());
  for (const std::string& id : ids) {
    auto it = loaded.find(id);
    if (it == loaded.end()) return InvalidArgument("{}: scan {} of the {} split is missing", root.string(), id, s);
    out.push_back(std::move(graphs[it->second]));
  }
  return out;
}

StatusOr<std::vector<ScanIndexEntry>> LoadScanIndex(const fs::path& root) {
  const fs::path file = root / "3RScan" / "3RScan.json";
  SGALIGN_ASSIGN_OR_RETURN(Json doc, ReadJson(file));
  if (!doc.is_array()) return InvalidArgument("{}: expected a list of reference scans", file.string());
  std::vector<ScanIndexEntry> out;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const Json& e = doc[i];
    const std::string where = fmt::format("{}: entry {}", file.string(), i);
    if (!e.is_object() || !e.contains("reference") || !e["reference"].is_string()) {
      return InvalidArgument("{}: expected {{\"reference\": id, ...}}", where);
    }
    ScanIndexEntry entry;
    entry.reference_id = e["reference"].get<std::string>();
    if (e.contains("type") && e["type"].is_string()) entry.split = e["type"].get<std::string>();
    if (e.contains("room_type") && e["room_type"].is_string()) entry.room_type = e["room_type"].get<std::string>();
    if (e.contains("scans")) {
      if (!e["scans"].is_array()) return InvalidArgument("{}: \"scans\" must be a list", where);
      for (const Json& r : e["scans"]) {
        if (!r.is_object() || !r.contains("reference") || !r["reference"].is_string()) {
          return InvalidArgument("{}: rescan without \"reference\"", where);
        }
        RescanInfo info;
        info.scan_id = r["reference"].get<std::string>();
        info.reference_id = entry.reference_id;
        const std::string rwhere = where + ": rescan " + info.scan_id;
        if (r.contains("transform")) {
          SGALIGN_ASSIGN_OR_RETURN(info.to_reference, ReadMatrix(r["transform"], rwhere + ": transform"));
        }
        if (r.contains("removed")) { SGALIGN_ASSIGN_OR_RETURN(info.removed, ReadIds(r["removed"], rwhere + ": removed")); }
        if (r.contains("added")) { SGALIGN_ASSIGN_OR_RETURN(info.added, ReadIds(r["added"], rwhere + ": added")); }
        if (r.contains("rigid")) {
          if (!r["rigid"].is_array()) return InvalidArgument("{}: \"rigid\" must be a list", rwhere);
          for (const Json& m : r["rigid"]) {
            if (!m.is_object() || !m.contains("instance_reference") || !m["instance_reference"].is_number_integer()) {
              return InvalidArgument("{}: rigid entry without \"instance_reference\"", rwhere);
            }
            const auto id = static_cast<std::int32_t>(m["instance_reference"].get<std::int64_t>());
            info.moved.push_back(id);
            if (m.contains("transform")) {
              SGALIGN_ASSIGN_OR_RETURN(info.moved_transforms[id], ReadMatrix(m["transform"], rwhere + ": rigid transform"));
            }
          }
        }
        if (r.contains("relabelled")) {
          if (!r["relabelled"].is_array()) return InvalidArgument("{}: \"relabelled\" must be a list", rwhere);
          for (const Json& m : r["relabelled"]) {
            if (!m.is_object() || !m.contains("id") || !m["id"].is_number_integer()) {
              return InvalidArgument("{}: relabelled entry without \"id\"", rwhere);
            }
            info.relabelled.push_back(static_cast<std::int32_t>(m["id"].get<std::int64_t>()));
          }
        }
        entry.rescans.push_back(std::move(info));
      }
    }
    out.push_back(std::move(entry));
  }
  return out;
}

}  // namespace sgalign

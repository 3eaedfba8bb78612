#include "sgalign/preprocess/feature_export.h"

#include <unistd.h>

#include <atomic>
#include <cstring>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sgalign/core/predicates.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/npy.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr std::uintmax_t kMaxIndexBytes = std::uintmax_t{1} << 30;  // 1 GiB

// ---------------------------------------------------------------------------------------------
// Consistency of a set in memory (checked before anything is written).

Status ValidateScene(const SceneFeatures& f, std::size_t index, int num_points, int vocab_size) {
  const auto n = static_cast<Eigen::Index>(f.object_ids.size());
  auto fail = [&](std::string_view what) {
    return InvalidArgument("feature set scene {} ('{}'): {}", index, f.scene_id, what);
  };
  if (f.num_points != num_points) {
    return fail(fmt::format("{} points per object, the set has {}", f.num_points, num_points));
  }
  if (f.points.rows() != n * num_points) {
    return fail(
        fmt::format("{} point rows for {} objects of {} points", f.points.rows(), n, num_points));
  }
  if (f.structure.rows() != n) return fail("structure rows differ from the object count");
  if (f.relationships.rows() != n || f.relationships.cols() != kNumPredicates) {
    return fail(fmt::format("relationships are {}x{}, expected {}x{}", f.relationships.rows(),
                            f.relationships.cols(), n, kNumPredicates));
  }
  if (f.attributes.rows() != n || f.attributes.cols() != vocab_size) {
    return fail(fmt::format("attributes are {}x{}, expected {}x{}", f.attributes.rows(),
                            f.attributes.cols(), n, vocab_size));
  }
  for (const auto& e : f.edges) {
    if (e[0] < 0 || e[0] >= n || e[1] < 0 || e[1] >= n) {
      return fail(fmt::format("edge ({}, {}) outside rows 0..{}", e[0], e[1], n - 1));
    }
  }
  return Status::Ok();
}

Status ValidateFeatureSet(const FeatureSet& set) {
  if (set.num_points < 1) return InvalidArgument("feature set: num_points {} < 1", set.num_points);
  if (set.vocab_size < 0) return InvalidArgument("feature set: vocab_size {} < 0", set.vocab_size);
  if (!set.vocabulary_terms.empty() &&
      set.vocabulary_terms.size() != static_cast<std::size_t>(set.vocab_size)) {
    return InvalidArgument("feature set: {} vocabulary terms for vocab_size {}",
                           set.vocabulary_terms.size(), set.vocab_size);
  }
  std::size_t total = 0;
  for (std::size_t i = 0; i < set.scenes.size(); ++i) {
    SGALIGN_RETURN_IF_ERROR(ValidateScene(set.scenes[i], i, set.num_points, set.vocab_size));
    total += set.scenes[i].object_ids.size();
  }
  if (total > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    return InvalidArgument("feature set: {} objects exceed the int32 row range", total);
  }
  const auto num_scenes = static_cast<int>(set.scenes.size());
  for (std::size_t p = 0; p < set.pairs.size(); ++p) {
    const FeaturePair& pair = set.pairs[p];
    if (pair.src < 0 || pair.src >= num_scenes || pair.ref < 0 || pair.ref >= num_scenes) {
      return InvalidArgument("feature set pair {}: scenes ({}, {}) outside 0..{}", p, pair.src,
                             pair.ref, num_scenes - 1);
    }
    const int ns = set.scenes[static_cast<std::size_t>(pair.src)].num_objects();
    const int nr = set.scenes[static_cast<std::size_t>(pair.ref)].num_objects();
    for (const auto& a : pair.anchors) {
      if (a[0] < 0 || a[0] >= ns || a[1] < 0 || a[1] >= nr) {
        return InvalidArgument("feature set pair {}: anchor ({}, {}) outside the scenes' rows", p,
                               a[0], a[1]);
      }
    }
  }
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// index.json

Json OptionsJson(const FeatureOptions& o) {
  Json j;
  j["num_points"] = o.num_points;
  j["min_object_points"] = o.min_object_points;
  j["min_objects"] = o.min_objects;
  j["structure_edges"] = std::string(StructureEdgesName(o.structure_edges));
  j["histogram_direction"] = std::string(HistogramDirectionName(o.histogram.direction));
  j["histogram_unrelated_as_none"] = o.histogram.count_unrelated_as_none;
  j["seed"] = o.seed;
  j["frame"] = std::string(FeatureFrameName(o.frame));
  // Written only for graph-only sets, so that point sets stay as they were.
  if (o.graph_only) j["geometry"] = "centres";
  return j;
}

Json IndexJson(const FeatureSet& set) {
  Json j;
  j["format"] = std::string(kFeatureSetFormat);
  j["version"] = kFeatureSetVersion;
  j["num_points"] = set.num_points;
  j["vocabulary"] = set.vocabulary;
  j["vocab_size"] = set.vocab_size;
  j["vocabulary_terms"] = set.vocabulary_terms;
  j["options"] = OptionsJson(set.options);
  std::size_t objects = 0;
  std::size_t edges = 0;
  Json scenes = Json::array();
  for (const SceneFeatures& f : set.scenes) {
    scenes.push_back({{"id", f.scene_id},
                      {"object_offset", objects},
                      {"num_objects", f.object_ids.size()},
                      {"edge_offset", edges},
                      {"num_edges", f.edges.size()}});
    objects += f.object_ids.size();
    edges += f.edges.size();
  }
  j["total_objects"] = objects;
  j["total_edges"] = edges;
  j["scenes"] = std::move(scenes);
  Json pairs = Json::array();
  for (const FeaturePair& p : set.pairs) {
    Json anchors = Json::array();
    for (const auto& a : p.anchors) anchors.push_back({a[0], a[1]});
    pairs.push_back({{"src", p.src}, {"ref", p.ref}, {"overlap", p.overlap}, {"anchors", anchors}});
  }
  j["pairs"] = std::move(pairs);
  return j;
}

// ---------------------------------------------------------------------------------------------
// Writing

Status WriteArrays(const fs::path& dir, const FeatureSet& set) {
  std::size_t total = 0;
  std::size_t total_edges = 0;
  for (const SceneFeatures& f : set.scenes) {
    total += f.object_ids.size();
    total_edges += f.edges.size();
  }
  const auto p = static_cast<std::size_t>(set.num_points);
  const auto v = static_cast<std::size_t>(set.vocab_size);
  const std::size_t s = set.scenes.size();
  {
    std::vector<float> points;
    points.reserve(total * p * 3);
    for (const SceneFeatures& f : set.scenes) {
      points.insert(points.end(), f.points.data(), f.points.data() + f.points.size());
    }
    SGALIGN_RETURN_IF_ERROR(WriteNpyFloat32(dir / "points.npy", {total, p, 3}, points));
  }
  std::vector<float> centres;
  std::vector<float> structure;
  std::vector<float> relationships;
  std::vector<float> attributes;
  std::vector<std::int32_t> object_ids;
  std::vector<std::int32_t> edges;
  centres.reserve(s * 3);
  structure.reserve(total * 3);
  relationships.reserve(total * kNumPredicates);
  attributes.reserve(total * v);
  object_ids.reserve(total);
  edges.reserve(total_edges * 2);
  for (const SceneFeatures& f : set.scenes) {
    centres.insert(centres.end(), f.centre.data(), f.centre.data() + 3);
    structure.insert(structure.end(), f.structure.data(), f.structure.data() + f.structure.size());
    relationships.insert(relationships.end(), f.relationships.data(),
                         f.relationships.data() + f.relationships.size());
    attributes.insert(attributes.end(), f.attributes.data(),
                      f.attributes.data() + f.attributes.size());
    object_ids.insert(object_ids.end(), f.object_ids.begin(), f.object_ids.end());
    for (const auto& e : f.edges) edges.insert(edges.end(), e.begin(), e.end());
  }
  SGALIGN_RETURN_IF_ERROR(WriteNpyFloat32(dir / "centres.npy", {s, 3}, centres));
  SGALIGN_RETURN_IF_ERROR(WriteNpyFloat32(dir / "structure.npy", {total, 3}, structure));
  SGALIGN_RETURN_IF_ERROR(WriteNpyFloat32(
      dir / "relationships.npy", {total, static_cast<std::size_t>(kNumPredicates)}, relationships));
  SGALIGN_RETURN_IF_ERROR(WriteNpyFloat32(dir / "attributes.npy", {total, v}, attributes));
  SGALIGN_RETURN_IF_ERROR(WriteNpyInt32(dir / "object_ids.npy", {total}, object_ids));
  SGALIGN_RETURN_IF_ERROR(WriteNpyInt32(dir / "edges.npy", {total_edges, 2}, edges));
  return Status::Ok();
}

std::string UniqueSuffix() {
  static std::atomic<unsigned> counter{0};
  return fmt::format("{}-{}", ::getpid(), counter++);
}

// True when `dir` may be replaced: empty, or holding a feature set's index.json.
bool IsReplaceable(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_empty(dir, ec) && !ec) return true;
  auto text = ReadFileBytes(dir / "index.json", kMaxIndexBytes);
  if (!text.ok()) return false;
  try {
    const auto j = nlohmann::json::parse(*text);
    return j.is_object() && j.value("format", std::string()) == kFeatureSetFormat;
  } catch (const nlohmann::json::exception&) {
    return false;
  }
}

}  // namespace

Status WriteFeatureSet(const fs::path& dir, const FeatureSet& set) {
  SGALIGN_RETURN_IF_ERROR(ValidateFeatureSet(set));
  if (dir.filename().empty()) return InvalidArgument("{}: not a directory name", dir.string());
  std::error_code ec;
  const bool exists = fs::exists(dir, ec);
  if (exists && (!fs::is_directory(dir, ec) || !IsReplaceable(dir))) {
    return FailedPrecondition(
        "{} exists and is not an (empty or) feature-set directory; "
        "refusing to replace it",
        dir.string());
  }
  fs::path parent = dir.parent_path();
  if (parent.empty()) parent = ".";
  fs::create_directories(parent, ec);
  if (ec) return IoError("{}: cannot create directory: {}", parent.string(), ec.message());

  const std::string name = dir.filename().string();
  const fs::path staging = parent / ("." + name + ".writing-" + UniqueSuffix());
  fs::create_directory(staging, ec);
  if (ec) return IoError("{}: cannot create directory: {}", staging.string(), ec.message());
  auto discard = [&staging]() {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
  };

  Status written = WriteArrays(staging, set);
  if (written.ok()) {
    std::string index;
    try {
      index = IndexJson(set).dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
    } catch (const nlohmann::json::exception& e) {
      written = Internal("feature set index: {}", e.what());
    }
    // index.json last: a directory without it is not a feature set.
    if (written.ok()) written = WriteFileAtomically(staging / "index.json", index + "\n");
  }
  if (!written.ok()) {
    discard();
    return written;
  }

  if (exists) {
    const fs::path old = parent / ("." + name + ".old-" + UniqueSuffix());
    fs::rename(dir, old, ec);
    if (ec) {
      discard();
      return IoError("{}: cannot move the previous feature set aside: {}", dir.string(),
                     ec.message());
    }
    fs::rename(staging, dir, ec);
    if (ec) {
      std::error_code restore;
      fs::rename(old, dir, restore);
      discard();
      return IoError("{}: cannot move the new feature set in place: {}", dir.string(),
                     ec.message());
    }
    fs::remove_all(old, ec);  // best effort; the new set is complete either way
    return Status::Ok();
  }
  fs::rename(staging, dir, ec);
  if (ec) {
    discard();
    return IoError("{}: cannot move the feature set in place: {}", dir.string(), ec.message());
  }
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// Reading

namespace {

// Reads an array and checks its dtype and shape; `expected` entries of -1 take any size.
StatusOr<NpyArray> ReadArray(const fs::path& file, std::string_view descr,
                             const std::vector<std::int64_t>& expected) {
  SGALIGN_ASSIGN_OR_RETURN(NpyArray a, ReadNpy(file));
  if (!a.fields.empty() || a.descr != descr) {
    return InvalidArgument("{}: dtype '{}', expected '{}'", file.string(),
                           a.fields.empty() ? a.descr : "structured", descr);
  }
  bool match = a.shape.size() == expected.size();
  for (std::size_t i = 0; match && i < expected.size(); ++i) {
    match = expected[i] < 0 || a.shape[i] == static_cast<std::size_t>(expected[i]);
  }
  if (!match) {
    std::string want;
    for (const auto e : expected)
      want += (want.empty() ? "" : ", ") + (e < 0 ? "*" : std::to_string(e));
    std::string got;
    for (const auto e : a.shape) got += (got.empty() ? "" : ", ") + std::to_string(e);
    return InvalidArgument("{}: shape ({}), expected ({})", file.string(), got, want);
  }
  return a;
}

template <typename T>
const T* As(const NpyArray& a) {
  static_assert(alignof(T) <= alignof(std::max_align_t));
  return reinterpret_cast<const T*>(a.data.data());  // NOLINT: npy data is T in C order
}

StatusOr<FeatureOptions> ParseOptions(const nlohmann::json& j) {
  FeatureOptions o;
  o.num_points = j.at("num_points").get<int>();
  o.min_object_points = j.at("min_object_points").get<std::size_t>();
  o.min_objects = j.at("min_objects").get<int>();
  const auto edges = ParseStructureEdges(j.at("structure_edges").get<std::string>());
  if (!edges)
    return InvalidArgument("unknown structure_edges '{}'", j.at("structure_edges").dump());
  o.structure_edges = *edges;
  const auto direction = ParseHistogramDirection(j.at("histogram_direction").get<std::string>());
  if (!direction) {
    return InvalidArgument("unknown histogram_direction '{}'", j.at("histogram_direction").dump());
  }
  o.histogram.direction = *direction;
  o.histogram.count_unrelated_as_none = j.at("histogram_unrelated_as_none").get<bool>();
  o.seed = j.at("seed").get<std::uint64_t>();
  // Sets written before the invariant variant existed are world-frame.
  const std::string frame = j.value("frame", std::string("world"));
  const auto parsed_frame = ParseFeatureFrame(frame);
  if (!parsed_frame) return InvalidArgument("unknown frame '{}' (world or invariant)", frame);
  o.frame = *parsed_frame;
  const std::string geometry = j.value("geometry", std::string("points"));
  if (geometry != "points" && geometry != "centres") {
    return InvalidArgument("unknown geometry '{}' (points or centres)", geometry);
  }
  o.graph_only = geometry == "centres";
  return o;
}

struct SceneRange {
  std::string id;
  std::size_t object_offset = 0;
  std::size_t num_objects = 0;
  std::size_t edge_offset = 0;
  std::size_t num_edges = 0;
};

// The index's meta data; nlohmann exceptions become INVALID_ARGUMENT naming the field.
StatusOr<FeatureSet> ParseIndex(const std::string& text, const std::string& where,
                                std::vector<SceneRange>& ranges) {
  FeatureSet set;
  try {
    const auto j = nlohmann::json::parse(text);
    if (!j.is_object()) return InvalidArgument("{}: not a JSON object", where);
    if (j.value("format", std::string()) != kFeatureSetFormat) {
      return InvalidArgument("{}: format is not '{}'", where, kFeatureSetFormat);
    }
    const int version = j.at("version").get<int>();
    if (version != kFeatureSetVersion) {
      return InvalidArgument("{}: version {} is not supported (this build reads version {})", where,
                             version, kFeatureSetVersion);
    }
    set.num_points = j.at("num_points").get<int>();
    set.vocabulary = j.at("vocabulary").get<std::string>();
    set.vocab_size = j.at("vocab_size").get<int>();
    if (j.contains("vocabulary_terms")) {
      set.vocabulary_terms = j.at("vocabulary_terms").get<std::vector<std::string>>();
    }
    auto options = ParseOptions(j.at("options"));
    if (!options.ok()) return options.status().WithContext(where + " options");
    set.options = *options;
    if (set.num_points < 1 || set.num_points > (1 << 16) || set.vocab_size < 0) {
      return InvalidArgument("{}: num_points {} or vocab_size {} out of range", where,
                             set.num_points, set.vocab_size);
    }
    for (const auto& s : j.at("scenes")) {
      ranges.push_back({s.at("id").get<std::string>(), s.at("object_offset").get<std::size_t>(),
                        s.at("num_objects").get<std::size_t>(),
                        s.at("edge_offset").get<std::size_t>(),
                        s.at("num_edges").get<std::size_t>()});
    }
    for (const auto& p : j.at("pairs")) {
      FeaturePair pair;
      pair.src = p.at("src").get<int>();
      pair.ref = p.at("ref").get<int>();
      pair.overlap = p.at("overlap").get<double>();
      for (const auto& a : p.at("anchors")) {
        if (!a.is_array() || a.size() != 2) {
          return InvalidArgument("{}: an anchor is not a [src_row, ref_row] pair", where);
        }
        pair.anchors.push_back({a[0].get<int>(), a[1].get<int>()});
      }
      set.pairs.push_back(std::move(pair));
    }
  } catch (const nlohmann::json::exception& e) {
    return InvalidArgument("{}: {}", where, e.what());
  }
  return set;
}

}  // namespace

StatusOr<FeatureSet> ReadFeatureSet(const fs::path& dir) {
  const fs::path index_file = dir / "index.json";
  SGALIGN_ASSIGN_OR_RETURN(const std::string text, ReadFileBytes(index_file, kMaxIndexBytes));
  std::vector<SceneRange> ranges;
  SGALIGN_ASSIGN_OR_RETURN(FeatureSet set, ParseIndex(text, index_file.string(), ranges));

  // Row ranges: contiguous, in order, covering every row.
  std::size_t total = 0;
  std::size_t total_edges = 0;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (ranges[i].object_offset != total || ranges[i].edge_offset != total_edges) {
      return InvalidArgument("{}: scene {} ('{}') does not start where the previous one ends",
                             index_file.string(), i, ranges[i].id);
    }
    total += ranges[i].num_objects;
    total_edges += ranges[i].num_edges;
  }
  const auto t = static_cast<std::int64_t>(total);
  const auto p = static_cast<std::int64_t>(set.num_points);
  SGALIGN_ASSIGN_OR_RETURN(const NpyArray points, ReadArray(dir / "points.npy", "<f4", {t, p, 3}));
  SGALIGN_ASSIGN_OR_RETURN(
      const NpyArray centres,
      ReadArray(dir / "centres.npy", "<f4", {static_cast<std::int64_t>(ranges.size()), 3}));
  SGALIGN_ASSIGN_OR_RETURN(const NpyArray structure,
                           ReadArray(dir / "structure.npy", "<f4", {t, 3}));
  SGALIGN_ASSIGN_OR_RETURN(const NpyArray relationships,
                           ReadArray(dir / "relationships.npy", "<f4", {t, kNumPredicates}));
  SGALIGN_ASSIGN_OR_RETURN(const NpyArray attributes,
                           ReadArray(dir / "attributes.npy", "<f4", {t, set.vocab_size}));
  SGALIGN_ASSIGN_OR_RETURN(const NpyArray object_ids,
                           ReadArray(dir / "object_ids.npy", "<i4", {t}));
  SGALIGN_ASSIGN_OR_RETURN(
      const NpyArray edges,
      ReadArray(dir / "edges.npy", "<i4", {static_cast<std::int64_t>(total_edges), 2}));

  const float* pts = As<float>(points);
  const float* ctr = As<float>(centres);
  const float* str = As<float>(structure);
  const float* rel = As<float>(relationships);
  const float* att = As<float>(attributes);
  const std::int32_t* ids = As<std::int32_t>(object_ids);
  const std::int32_t* edg = As<std::int32_t>(edges);
  const auto v = static_cast<std::size_t>(set.vocab_size);
  const auto np = static_cast<std::size_t>(set.num_points);
  set.scenes.reserve(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const SceneRange& r = ranges[i];
    const auto n = static_cast<Eigen::Index>(r.num_objects);
    SceneFeatures f;
    f.scene_id = r.id;
    f.num_points = set.num_points;
    f.frame = set.options.frame;
    f.object_ids.assign(ids + r.object_offset, ids + r.object_offset + r.num_objects);
    f.points = Eigen::Map<const RowPoints>(pts + r.object_offset * np * 3, n * set.num_points, 3);
    f.centre = Eigen::Map<const Eigen::Vector3f>(ctr + 3 * i);
    f.structure = Eigen::Map<const RowPoints>(str + r.object_offset * 3, n, 3);
    f.relationships =
        Eigen::Map<const RowMatrixXf>(rel + r.object_offset * kNumPredicates, n, kNumPredicates);
    f.attributes =
        Eigen::Map<const RowMatrixXf>(att + r.object_offset * v, n, static_cast<Eigen::Index>(v));
    f.edges.resize(r.num_edges);
    for (std::size_t e = 0; e < r.num_edges; ++e) {
      f.edges[e] = {edg[2 * (r.edge_offset + e)], edg[2 * (r.edge_offset + e) + 1]};
    }
    set.scenes.push_back(std::move(f));
  }
  Status valid = ValidateFeatureSet(set);
  if (!valid.ok()) return DataLoss("{}: {}", dir.string(), valid.message());
  return set;
}

}  // namespace sgalign

#include "sgalign/generator/benchmark_generator.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <set>
#include <system_error>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sgalign/core/predicates.h"
#include "sgalign/generator/benchmark_writer.h"
#include "sgalign/generator/catalogue.h"
#include "sgalign/io/labelled_cloud.h"
#include "sgalign/io/npy.h"
#include "sgalign/io/ply.h"
#include "sgalign/io/rscan.h"

namespace sgalign::generator {
namespace {

namespace fs = std::filesystem;

// Stream tags for DeriveSeed: every purpose has its own stream.
enum Stream : std::uint64_t {
  kRoomStream = 1, kScanIdStream = 2, kScanStream = 3, kNoiseStream = 4, kPredictionStream = 5,
  kNonOverlapStream = 6, kPlanStream = 7, kPartialStream = 8, kClutterStream = 9, kCaptureStream = 10,
};

constexpr std::array<const char*, 3> kSplits = {"train", "val", "test"};

struct RoomPlan {
  int index = 0;
  std::string split;
  std::uint64_t seed = 0;
  std::vector<std::string> scan_ids;  // reference first
};

struct ScanResult {
  ScanRecord record;
  SceneGraph meta;                      // the whole scan without points
  std::vector<SceneGraph> subscenes;    // without points
  std::vector<Eigen::Matrix4f> moved;   // per sub-scene
  std::vector<PairRecord> pairs;
  std::array<std::vector<SceneGraph>, kNoiseScenarios.size()> noise;  // val and test splits
  std::vector<SceneGraph> predicted;    // val and test splits, without points
  std::vector<PairRecord> predicted_pairs;
};

struct RoomResult {
  std::vector<ScanResult> scans;
};

std::string ScanUuid(std::uint64_t seed, int room, int scan) {
  Rng rng(DeriveSeed(seed, {kScanIdStream, static_cast<std::uint64_t>(room), static_cast<std::uint64_t>(scan)}));
  const std::uint64_t a = rng.NextU64();
  const std::uint64_t b = rng.NextU64();
  return fmt::format("{:08x}-{:04x}-{:04x}-{:04x}-{:012x}", a >> 32, (a >> 16) & 0xFFFF, a & 0xFFFF,
                     b >> 48, b & 0xFFFFFFFFFFFFULL);
}

SceneGraph WithoutPoints(const SceneGraph& g) {
  SceneGraph out;
  out.scene_id = g.scene_id;
  out.relationships = g.relationships;
  out.objects.reserve(g.objects.size());
  for (const SceneObject& o : g.objects) {
    SceneObject c = o;
    c.points = {};
    out.objects.push_back(std::move(c));
  }
  return out;
}

Status MakeDirs(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return IoError("{}: cannot create folder: {}", dir.string(), ec.message());
  return Status::Ok();
}

Eigen::Matrix4f ToMatrix(const Eigen::Isometry3f& t) { return t.matrix(); }

// Everything about one room: its reference scan and rescans, their files (PLY, trajectory,
// sub-scene data.npy, predicted data.npy) and the metadata the aggregate files need.
StatusOr<RoomResult> GenerateRoomScans(const BenchmarkConfig& config, const RoomPlan& plan,
                                       const fs::path& out) {
  RoomResult result;
  Rng rng(plan.seed);
  const RoomType type = DrawRoomType(rng);
  Room reference = GenerateRoom(type, config.layout, rng);
  {
    Rng clutter_rng(DeriveSeed(plan.seed, {kClutterStream}));
    AddUnannotatedClutter(reference, config.clutter, clutter_rng);
  }
  // Validation gets every set test has, so that anything can be tuned on it.
  const bool evaluated = plan.split != "train";

  std::vector<Room> states = {reference};
  std::vector<RescanChanges> changes = {RescanChanges{}};
  for (std::size_t k = 1; k < plan.scan_ids.size(); ++k) {
    Rescan r = MakeRescan(reference, config.rescans, rng);
    states.push_back(std::move(r.room));
    changes.push_back(std::move(r.changes));
  }
  std::vector<Eigen::Isometry3f> frames;
  for (std::size_t k = 0; k < plan.scan_ids.size(); ++k) frames.push_back(RandomScanFrame(rng));

  for (std::size_t k = 0; k < plan.scan_ids.size(); ++k) {
    const std::string& scan_id = plan.scan_ids[k];
    Rng srng(DeriveSeed(plan.seed, {kScanStream, k}));
    const Room& room = states[k];
    const std::vector<Relationship> rels = DeriveRelationships(room, config.relationships, srng);
    ScanSamplingParams sampling = config.sampling;
    if (k > 0) sampling.brightness *= srng.UniformF(0.85F, 1.15F);  // other light, other day
    const SceneGraph scan = SampleScan(scan_id, room, frames[k], rels, sampling, srng);
    const fs::path scan_dir = out / "3RScan" / scan_id;
    SGALIGN_RETURN_IF_ERROR(MakeDirs(scan_dir));
    const LabelledCloud labelled = LabelledCloudFromSceneGraph(scan);
    SGALIGN_RETURN_IF_ERROR(WriteLabelledPly(scan_dir / std::string(kRScanLabelledMeshFile), labelled));

    std::vector<Eigen::Isometry3f> trajectory = GenerateTrajectory(room, config.trajectory, srng);
    for (auto& pose : trajectory) pose = frames[k] * pose;
    SGALIGN_RETURN_IF_ERROR(WriteTrajectory(scan_dir / "trajectory.txt", trajectory, config.camera));

    ScanResult sr;
    sr.record.scan_id = scan_id;
    sr.record.reference_id = plan.scan_ids.front();
    sr.record.split = plan.split;
    sr.record.room_type = std::string(RoomTypeName(type));
    // rescan frame -> room -> reference frame
    sr.record.to_reference = ToMatrix(frames[0] * frames[k].inverse());
    sr.record.changes = changes[k];
    for (MovedObject& m : sr.record.changes.moved) {
      // In the reference scan's frame: where the object was -> where it is now.
      m.transform = (frames[0].matrix() * m.transform * frames[0].inverse().matrix());
    }
    sr.meta = WithoutPoints(scan);

    // Sub-scenes along the walk: the surface each group of frames saw (cut on the scan's
    // vertices), then an independent capture of it.
    std::vector<SubsceneCut> cuts = CutSubscenes(scan.scan_cloud->points.xyz, trajectory, config.camera,
                                                 config.depth, config.subscenes, srng);
    if (config.subscenes.partial_object_probability > 0.0) {
      // Partial views are a walk passing furniture from one side; how much of a floor, wall or
      // ceiling a sub-scene holds is already the frames' cut, so structure is never cut again.
      std::unordered_set<std::int32_t> structural;
      for (const PlacedObject& o : room.objects) {
        if (IsStructural(o.design->label)) structural.insert(o.id);
      }
      std::vector<std::int32_t> cuttable = scan.scan_cloud->object_ids;
      for (std::int32_t& id : cuttable) {
        if (structural.count(id) != 0) id = 0;
      }
      Rng partial_rng(DeriveSeed(plan.seed, {kPartialStream, k}));
      for (SubsceneCut& cut : cuts) {
        MakeObjectsPartial(cut, scan.scan_cloud->points.xyz, cuttable, config.subscenes, partial_rng);
      }
    }
    const PointKdTree scan_tree(scan.scan_cloud->points.xyz);
    std::vector<SubsceneCut> kept_cuts;
    std::vector<std::vector<std::uint32_t>> kept_vertices;  // per captured point: its scan vertex
    std::vector<SceneGraph> graphs;
    for (SubsceneCut& cut : cuts) {
      Rng capture_rng(DeriveSeed(plan.seed, {kCaptureStream, k, static_cast<std::uint64_t>(cut.index)}));
      Capture capture = CaptureSubscene(room, frames[k], sampling, *scan.scan_cloud, scan_tree, cut,
                                        config.capture, capture_rng);
      SceneGraph g = SubsceneGraph(scan, std::move(capture.cloud), fmt::format("{}_{}", scan_id, cut.index),
                                   config.subscenes);
      if (static_cast<int>(PresentObjects(g, config.subscenes.min_object_points).size()) <
          config.subscenes.min_objects) {
        continue;
      }
      kept_cuts.push_back(std::move(cut));
      kept_vertices.push_back(std::move(capture.scan_vertex));
      graphs.push_back(std::move(g));
    }
    if (static_cast<int>(graphs.size()) > config.subscenes.max_per_scan) {
      const auto keep = SampleWithoutReplacement(srng, graphs.size(), static_cast<std::size_t>(config.subscenes.max_per_scan));
      std::vector<SubsceneCut> c2;
      std::vector<std::vector<std::uint32_t>> v2;
      std::vector<SceneGraph> g2;
      for (std::size_t i : keep) {
        c2.push_back(std::move(kept_cuts[i]));
        v2.push_back(std::move(kept_vertices[i]));
        g2.push_back(std::move(graphs[i]));
      }
      kept_cuts.swap(c2);
      kept_vertices.swap(v2);
      graphs.swap(g2);
    }
    for (std::size_t i = 0; i < graphs.size(); ++i) {
      const fs::path dir = out / "subscenes" / "scenes" / graphs[i].scene_id;
      SGALIGN_RETURN_IF_ERROR(MakeDirs(dir));
      SGALIGN_RETURN_IF_ERROR(WriteSubscanNpy(dir / std::string(kSubscanDumpFile), LabelledCloudFromSceneGraph(graphs[i])));
      sr.moved.push_back(RandomRigidTransform(config.move, srng));
    }
    for (const SubscenePairInfo& p : FindPairs(kept_cuts, graphs, config.subscenes)) {
      sr.pairs.push_back({graphs[p.src].scene_id, graphs[p.ref].scene_id, p.overlap, p.anchor_ids});
    }

    if (evaluated) {
      for (std::size_t s = 0; s < kNoiseScenarios.size(); ++s) {
        for (std::size_t i = 0; i < graphs.size(); ++i) {
          Rng nrng(DeriveSeed(plan.seed, {kNoiseStream, k, i, s}));
          sr.noise[s].push_back(ApplySemanticNoise(WithoutPoints(graphs[i]), kNoiseScenarios[s], config.noise, nrng));
        }
      }
      // Predicted graphs: one segmentation per scan, then per sub-scene noise.
      Rng prng(DeriveSeed(plan.seed, {kPredictionStream, k}));
      std::unordered_map<std::int32_t, std::int32_t> supports;
      for (const PlacedObject& o : room.objects) {
        if (o.support_id != 0 && o.surface_index >= 0) supports[o.id] = o.support_id;
      }
      const PredictedSegmentation seg =
          PredictSegmentation(scan, supports, room.MaxId() + 1000, config.prediction, prng);
      std::vector<SceneGraph> predicted;
      for (std::size_t i = 0; i < graphs.size(); ++i) {
        SceneGraph pg = PredictSubsceneGraph(graphs[i], kept_vertices[i], seg, config.prediction,
                                             config.subscenes.min_listed_points,
                                             config.subscenes.min_object_points, prng);
        const fs::path dir = out / "subscenes" / "predicted" / "scenes" / pg.scene_id;
        SGALIGN_RETURN_IF_ERROR(MakeDirs(dir));
        SGALIGN_RETURN_IF_ERROR(WriteSubscanNpy(dir / std::string(kSubscanDumpFile), LabelledCloudFromSceneGraph(pg)));
        predicted.push_back(std::move(pg));
      }
      std::unordered_map<std::string, std::size_t> by_id;
      for (std::size_t i = 0; i < predicted.size(); ++i) by_id[predicted[i].scene_id] = i;
      for (const PairRecord& p : sr.pairs) {
        const auto a = PresentObjects(predicted[by_id[p.src]], config.subscenes.min_object_points);
        const auto b = PresentObjects(predicted[by_id[p.ref]], config.subscenes.min_object_points);
        PairRecord q = p;
        q.anchor_ids.clear();
        std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(q.anchor_ids));
        if (!q.anchor_ids.empty()) sr.predicted_pairs.push_back(std::move(q));
      }
      for (const SceneGraph& pg : predicted) sr.predicted.push_back(WithoutPoints(pg));
    }
    for (const SceneGraph& g : graphs) sr.subscenes.push_back(WithoutPoints(g));
    result.scans.push_back(std::move(sr));
  }
  return result;
}

std::vector<RoomPlan> PlanRooms(const BenchmarkConfig& config) {
  std::vector<RoomPlan> plans;
  Rng rng(DeriveSeed(config.seed, {kPlanStream}));
  const std::array<int, 3> targets = {config.train_rooms, config.val_rooms, config.test_rooms};
  int room = 0;
  for (std::size_t s = 0; s < kSplits.size(); ++s) {
    for (int r = 0; r < targets[s]; ++r) {
      RoomPlan plan;
      plan.index = room;
      plan.split = kSplits[s];
      plan.seed = DeriveSeed(config.seed, {kRoomStream, static_cast<std::uint64_t>(room)});
      const int scans = 1 + static_cast<int>(rng.Weighted(config.rescan_weights));
      for (int k = 0; k < scans; ++k) plan.scan_ids.push_back(ScanUuid(config.seed, room, k));
      plans.push_back(std::move(plan));
      ++room;
    }
  }
  return plans;
}

Status PrepareOutput(const fs::path& out, bool overwrite) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) return FailedPrecondition("{}: exists and is not a folder", out.string());
    if (!fs::is_empty(out, ec)) {
      if (!overwrite) {
        return FailedPrecondition("{}: folder is not empty (choose an empty folder or overwrite)", out.string());
      }
      for (const char* name : {"manifest.json", "3RScan", "3DSSG", "splits", "subscenes"}) {
        fs::remove_all(out / name, ec);
        if (ec) return IoError("{}: cannot remove: {}", (out / name).string(), ec.message());
      }
    }
  }
  for (const char* sub : {"3RScan", "3DSSG", "splits", "subscenes/scenes"}) {
    SGALIGN_RETURN_IF_ERROR(MakeDirs(out / sub));
  }
  return Status::Ok();
}

std::vector<PairRecord> NonOverlappingPairs(const std::vector<std::pair<std::string, int>>& subscenes,
                                            std::size_t count, std::uint64_t seed) {
  std::vector<PairRecord> pairs;
  if (subscenes.size() < 2) return pairs;
  Rng rng(seed);
  std::set<std::pair<std::size_t, std::size_t>> used;
  for (std::size_t attempt = 0; pairs.size() < count && attempt < 20 * count + 100; ++attempt) {
    const std::size_t a = rng.Index(subscenes.size());
    const std::size_t b = rng.Index(subscenes.size());
    if (subscenes[a].second == subscenes[b].second || !used.insert({a, b}).second) continue;
    pairs.push_back({subscenes[a].first, subscenes[b].first, 0.0, {}});
  }
  return pairs;
}

}  // namespace

StatusOr<BenchmarkConfig> PresetConfig(std::string_view preset, std::uint64_t seed) {
  BenchmarkConfig c;
  c.preset = std::string(preset);
  c.seed = seed;
  if (preset == "tiny") {
    c.train_rooms = 2;
    c.val_rooms = 2;
    c.test_rooms = 2;
  } else if (preset == "small") {
    c.train_rooms = 21;
    c.val_rooms = 12;
    c.test_rooms = 24;
  } else if (preset == "full") {
    c.train_rooms = 386;
    c.val_rooms = 26;
    c.test_rooms = 52;
  } else {
    return InvalidArgument("unknown preset \"{}\" (tiny, small, full)", preset);
  }
  return c;
}

StatusOr<BenchmarkSummary> GenerateBenchmark(const BenchmarkConfig& config, const fs::path& out_dir,
                                             const ProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (config.train_rooms < 0 || config.val_rooms < 0 || config.test_rooms < 0 ||
      config.train_rooms + config.val_rooms + config.test_rooms == 0) {
    return InvalidArgument("the benchmark needs at least one room");
  }
  if (config.rescan_weights.empty()) return InvalidArgument("rescan_weights is empty");
  SGALIGN_RETURN_IF_ERROR(PrepareOutput(out_dir, config.overwrite));
  const std::vector<RoomPlan> plans = PlanRooms(config);
  int total_scans = 0;
  for (const RoomPlan& plan : plans) total_scans += static_cast<int>(plan.scan_ids.size());

  std::vector<std::optional<RoomResult>> results(plans.size());
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mu;
  Status first_error;  // guarded by mu
  int scans_done = 0;  // guarded by mu
  auto worker = [&] {
    while (!failed.load()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= plans.size()) return;
      auto r = GenerateRoomScans(config, plans[i], out_dir);
      std::lock_guard<std::mutex> lock(mu);
      if (!r.ok()) {
        if (first_error.ok()) first_error = r.status().WithContext(fmt::format("room {}", i));
        failed = true;
        return;
      }
      results[i] = std::move(*r);
      scans_done += static_cast<int>(plans[i].scan_ids.size());
      if (progress) {
        progress({scans_done, total_scans,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()});
      }
    }
  };
  const int threads = std::max(1, config.threads > 0 ? config.threads
                                                     : static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min<int>(threads, static_cast<int>(plans.size())); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (!first_error.ok()) return first_error;

  // Aggregate files, in plan order.
  BenchmarkSummary summary;
  summary.rooms = static_cast<int>(plans.size());
  std::vector<ScanRecord> records;
  std::vector<SceneGraph> scan_graphs;
  std::map<std::string, std::vector<SceneGraph>> split_scan_graphs;
  std::vector<SceneGraph> all_subscenes;
  std::map<std::string, std::vector<SceneGraph>> split_subscenes;
  std::map<std::string, std::vector<std::string>> split_scan_ids, split_subscene_ids;
  std::map<std::string, std::vector<PairRecord>> split_pairs;
  std::map<std::string, std::vector<std::pair<std::string, int>>> split_rooms;
  std::vector<std::pair<std::string, Eigen::Matrix4f>> moved;
  std::array<std::vector<SceneGraph>, kNoiseScenarios.size()> noise;
  std::vector<SceneGraph> predicted;
  std::map<std::string, std::vector<PairRecord>> predicted_pairs;
  for (std::size_t r = 0; r < plans.size(); ++r) {
    for (ScanResult& s : results[r]->scans) {
      const std::string& split = plans[r].split;
      records.push_back(s.record);
      split_scan_ids[split].push_back(s.record.scan_id);
      split_scan_graphs[split].push_back(s.meta);
      scan_graphs.push_back(std::move(s.meta));
      for (std::size_t i = 0; i < s.subscenes.size(); ++i) {
        split_subscene_ids[split].push_back(s.subscenes[i].scene_id);
        split_rooms[split].push_back({s.subscenes[i].scene_id, static_cast<int>(r)});
        moved.push_back({s.subscenes[i].scene_id, s.moved[i]});
        all_subscenes.push_back(s.subscenes[i]);
        split_subscenes[split].push_back(std::move(s.subscenes[i]));
      }
      for (PairRecord& p : s.pairs) split_pairs[split].push_back(std::move(p));
      for (std::size_t k = 0; k < noise.size(); ++k) {
        for (SceneGraph& g : s.noise[k]) noise[k].push_back(std::move(g));
      }
      for (SceneGraph& g : s.predicted) predicted.push_back(std::move(g));
      for (PairRecord& p : s.predicted_pairs) predicted_pairs[split].push_back(std::move(p));
    }
    results[r].reset();
  }
  const fs::path sub = out_dir / "subscenes";
  SGALIGN_RETURN_IF_ERROR(WriteRScanIndex(out_dir / "3RScan" / "3RScan.json", records));
  SGALIGN_RETURN_IF_ERROR(WriteRScanObjectsJson(out_dir / "3DSSG" / "objects.json", scan_graphs));
  SGALIGN_RETURN_IF_ERROR(WriteRScanRelationshipsJson(out_dir / "3DSSG" / "relationships.json", scan_graphs));
  std::string predicate_list;
  for (std::string_view p : kPredicates) predicate_list += std::string(p) + "\n";
  SGALIGN_RETURN_IF_ERROR(WriteTextFile(out_dir / "3DSSG" / "relationships.txt", predicate_list));
  SGALIGN_RETURN_IF_ERROR(WriteRScanObjectsJson(sub / "objects.json", all_subscenes));
  SGALIGN_RETURN_IF_ERROR(WriteRScanRelationshipsJson(sub / "relationships.json", all_subscenes));
  SGALIGN_RETURN_IF_ERROR(WriteMovedTransforms(sub / "moved_transforms.json", moved));
  for (std::size_t s = 0; s < kSplits.size(); ++s) {
    const std::string split = kSplits[s];
    SGALIGN_RETURN_IF_ERROR(WriteIdList(out_dir / "splits" / (split + "_scans.txt"), split_scan_ids[split]));
    SGALIGN_RETURN_IF_ERROR(WriteRScanObjectsJson(out_dir / "3DSSG" / ("objects_" + split + ".json"), split_scan_graphs[split]));
    SGALIGN_RETURN_IF_ERROR(WriteRScanRelationshipsJson(out_dir / "3DSSG" / ("relationships_" + split + ".json"), split_scan_graphs[split]));
    SGALIGN_RETURN_IF_ERROR(WriteIdList(sub / (split + "_subscenes.txt"), split_subscene_ids[split]));
    SGALIGN_RETURN_IF_ERROR(WriteRScanObjectsJson(sub / ("objects_" + split + ".json"), split_subscenes[split]));
    SGALIGN_RETURN_IF_ERROR(WriteRScanRelationshipsJson(sub / ("relationships_" + split + ".json"), split_subscenes[split]));
    SGALIGN_RETURN_IF_ERROR(WritePairs(sub / ("anchors_" + split + ".json"), split_pairs[split]));
    SplitCounts& counts = summary.splits[split];
    counts.scans = static_cast<int>(split_scan_ids[split].size());
    counts.rooms = static_cast<int>(std::count_if(plans.begin(), plans.end(),
                                                  [&split](const RoomPlan& p) { return p.split == split; }));
    counts.subscenes = static_cast<int>(split_subscene_ids[split].size());
    counts.pairs = static_cast<int>(split_pairs[split].size());
    if (split != "train") {
      const auto pairs = NonOverlappingPairs(split_rooms[split], split_pairs[split].size(),
                                             DeriveSeed(config.seed, {kNonOverlapStream, s}));
      SGALIGN_RETURN_IF_ERROR(WritePairs(sub / ("nonoverlapping_" + split + ".json"), pairs));
      counts.non_overlapping_pairs = static_cast<int>(pairs.size());
    }
  }
  for (std::size_t k = 0; k < kNoiseScenarios.size(); ++k) {
    const fs::path dir = sub / "noise" / std::string(NoiseScenarioName(kNoiseScenarios[k]));
    SGALIGN_RETURN_IF_ERROR(MakeDirs(dir));
    SGALIGN_RETURN_IF_ERROR(WriteRScanObjectsJson(dir / "objects.json", noise[k]));
    SGALIGN_RETURN_IF_ERROR(WriteRScanRelationshipsJson(dir / "relationships.json", noise[k]));
  }
  SGALIGN_RETURN_IF_ERROR(MakeDirs(sub / "predicted"));
  SGALIGN_RETURN_IF_ERROR(WriteRScanObjectsJson(sub / "predicted" / "objects.json", predicted));
  SGALIGN_RETURN_IF_ERROR(WriteRScanRelationshipsJson(sub / "predicted" / "relationships.json", predicted));
  for (const char* split : {"val", "test"}) {
    SGALIGN_RETURN_IF_ERROR(WritePairs(sub / "predicted" / (std::string("anchors_") + split + ".json"),
                                       predicted_pairs[split]));
  }

  nlohmann::ordered_json manifest;
  manifest["generator"] = std::string(kGeneratorVersion);
  manifest["layout_version"] = 2;
  manifest["preset"] = config.preset;
  manifest["seed"] = config.seed;
  manifest["rooms"] = summary.rooms;
  nlohmann::ordered_json splits = nlohmann::ordered_json::object();
  for (const char* split : kSplits) {
    const SplitCounts& c = summary.splits[split];
    splits[split] = {{"rooms", c.rooms}, {"scans", c.scans}, {"subscenes", c.subscenes}, {"pairs", c.pairs},
                     {"non_overlapping_pairs", c.non_overlapping_pairs}};
  }
  manifest["splits"] = splits;
  nlohmann::ordered_json scenarios = nlohmann::ordered_json::array();
  for (NoiseScenario s : kNoiseScenarios) scenarios.push_back(std::string(NoiseScenarioName(s)));
  manifest["noise_scenarios"] = scenarios;
  manifest["wrong_label_attributes"] = config.noise.wrong_label_attributes;
  manifest["predicted_pairs"] = {{"val", predicted_pairs["val"].size()}, {"test", predicted_pairs["test"].size()}};
  SGALIGN_RETURN_IF_ERROR(WriteTextFile(out_dir / "manifest.json", manifest.dump(1) + "\n"));
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace sgalign::generator

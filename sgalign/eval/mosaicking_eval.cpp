#include "sgalign/eval/mosaicking_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>
#include <numbers>
#include <numeric>
#include <random>
#include <set>
#include <thread>
#include <unordered_map>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/eval/bootstrap.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/mosaic.h"
#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// Sub-scene ids are "<scan>_<k>" (benchmark.md).
std::string ScanOf(const std::string& id) {
  const std::size_t cut = id.rfind('_');
  return cut == std::string::npos ? id : id.substr(0, cut);
}
int IndexOf(const std::string& id) {
  const std::size_t cut = id.rfind('_');
  if (cut == std::string::npos) return 0;
  try {
    return std::stoi(id.substr(cut + 1));
  } catch (...) {
    return 0;
  }
}

// A wrong transform in place of `t`: a yaw of 30..180 degrees either way and a horizontal shift
// of 1..3 m, applied after it.
Eigen::Matrix4f Corrupted(const Eigen::Matrix4f& t, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> unit(0.F, 1.F);
  const float deg = 30.F + 150.F * unit(rng);
  const float yaw = (unit(rng) < 0.5F ? -1.F : 1.F) * deg * std::numbers::pi_v<float> / 180.F;
  const float dir = 2.F * std::numbers::pi_v<float> * unit(rng);
  const float dist = 1.F + 2.F * unit(rng);
  return YawTranslationTransform(yaw, {dist * std::cos(dir), dist * std::sin(dir), 0.F}) * t;
}

// How many edge-disjoint paths (at most `wanted`) of the successful edges that `usable` marks
// (all of them when empty), edge `e` aside, join the ends of edge `e`: unit capacities in both
// directions, one augmenting path at a time.
int DisjointPaths(const std::vector<MosaicEdge>& edges, const std::vector<bool>& usable,
                  std::size_t e, int n, int wanted) {
  const auto un = static_cast<std::size_t>(n);
  std::vector<std::vector<int>> capacity(un, std::vector<int>(un, 0));
  for (std::size_t f = 0; f < edges.size(); ++f) {
    if (f == e || (!usable.empty() && !usable[f]) || !edges[f].registration.success) continue;
    const auto a = static_cast<std::size_t>(edges[f].src_index);
    const auto b = static_cast<std::size_t>(edges[f].ref_index);
    ++capacity[a][b];
    ++capacity[b][a];
  }
  const int source = edges[e].src_index;
  const int sink = edges[e].ref_index;
  for (int path = 0; path < wanted; ++path) {
    std::vector<int> from(un, -1);
    from[static_cast<std::size_t>(source)] = source;
    std::vector<int> queue = {source};
    for (std::size_t q = 0; q < queue.size() && from[static_cast<std::size_t>(sink)] < 0; ++q) {
      const auto u = static_cast<std::size_t>(queue[q]);
      for (std::size_t v = 0; v < un; ++v) {
        if (capacity[u][v] > 0 && from[v] < 0) {
          from[v] = static_cast<int>(u);
          queue.push_back(static_cast<int>(v));
        }
      }
    }
    if (from[static_cast<std::size_t>(sink)] < 0) return path;
    for (int v = sink; v != source; v = from[static_cast<std::size_t>(v)]) {
      const auto u = static_cast<std::size_t>(from[static_cast<std::size_t>(v)]);
      --capacity[u][static_cast<std::size_t>(v)];
      ++capacity[static_cast<std::size_t>(v)][u];
    }
  }
  return wanted;
}

// Whether successful edge `e` lies on a cycle of the successful edges: its ends stay connected
// without it. A wrong edge on no cycle (a bridge) cannot be detected by any consistency check.
bool OnCycle(const std::vector<MosaicEdge>& edges, std::size_t e, int n) {
  return DisjointPaths(edges, {}, e, n, 1) == 1;
}

struct ScanBatch {
  const SceneGraph* scan = nullptr;
  std::vector<std::string> ids;  // by sub-scene index; ids.front() is the origin
};

// Runs `work(i)` for i in [0, n) on `threads` threads; the first error wins.
Status ParallelFor(int n, int threads, const std::function<Status(int)>& work) {
  std::atomic<int> next{0};
  std::mutex mu;
  Status first;
  const auto loop = [&] {
    for (int i = next++; i < n; i = next++) {
      Status s = work(i);
      if (!s.ok()) {
        std::lock_guard lock(mu);
        if (first.ok()) first = s;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, n); ++t) pool.emplace_back(loop);
  loop();
  for (std::thread& t : pool) t.join();
  return first;
}

struct SettingScenes {
  const BenchmarkSplit& split;
  bool moved = false;
  std::vector<SceneGraph> moved_scenes;
  const SceneGraph& Scene(const std::string& id) const {
    const std::size_t i = split.index.at(id);
    return moved ? moved_scenes[i] : split.subscenes[i];
  }
  Eigen::Matrix4f Pose(const std::string& id) const {  // scan frame -> this sub-scene's frame
    return moved ? split.moved_transforms.at(id) : Eigen::Matrix4f::Identity();
  }
};

// Each sub-scene's pose against the ground truth.
std::vector<MosaicSceneRecord> Placements(const MosaicResult& mosaic, const SettingScenes& view,
                                          const ScanBatch& batch) {
  std::vector<MosaicSceneRecord> out;
  const std::string& origin = batch.ids.front();
  for (std::size_t i = 0; i < batch.ids.size(); ++i) {
    const std::string& id = batch.ids[i];
    MosaicSceneRecord rec;
    rec.subscene_id = id;
    rec.placed = mosaic.poses[i].has_value();
    if (rec.placed) {
      const Eigen::Matrix4f truth = view.Pose(origin) * InverseRigidTransform(view.Pose(id));
      rec.rre_deg = RelativeRotationErrorDeg(*mosaic.poses[i], truth);
      rec.rte_cm = RelativeTranslationErrorCm(*mosaic.poses[i], truth);
      rec.within_target = rec.rte_cm <= kMosaicTargetRteCm && rec.rre_deg <= kMosaicTargetRreDeg;
    }
    out.push_back(rec);
  }
  return out;
}

StatusOr<MosaicRunRecord> Evaluate(const std::string& method, const MosaicResult& mosaic,
                                   const SettingScenes& view, const ScanBatch& batch) {
  MosaicRunRecord run;
  run.method = method;
  run.edges_kept = static_cast<int>(mosaic.edges.size());
  run.edges_rejected = static_cast<int>(mosaic.rejected_edges.size());
  const std::string& origin = batch.ids.front();
  run.scenes = Placements(mosaic, view, batch);
  std::vector<const PointCloud*> clouds;
  for (const std::string& id : batch.ids) clouds.push_back(&view.Scene(id).scan_cloud->points);
  SGALIGN_ASSIGN_OR_RETURN(MergedMosaic merged, MergeMosaic(clouds, mosaic));
  const std::vector<Eigen::Vector3f> in_scan =
      TransformPoints(InverseRigidTransform(view.Pose(origin)), merged.merged.xyz);
  SGALIGN_ASSIGN_OR_RETURN(run.map,
                           EvaluateReconstruction(in_scan, batch.scan->scan_cloud->points.xyz));
  return run;
}

// Register() of every (src, ref) job on `threads` threads, as pair tasks run; a scene the
// pipeline rejects (FAILED_PRECONDITION) is a failed edge. ms: each registration's wall time.
StatusOr<std::vector<MosaicEdge>> RegisterPairs(const AlignmentPipeline& pipeline,
                                                const std::vector<const SceneGraph*>& scenes,
                                                const std::vector<std::pair<int, int>>& jobs,
                                                const RegisterOptions& options, int threads,
                                                std::vector<double>* ms) {
  std::vector<MosaicEdge> edges(jobs.size());
  ms->assign(jobs.size(), 0.0);
  SGALIGN_RETURN_IF_ERROR(ParallelFor(static_cast<int>(jobs.size()), threads, [&](int j) -> Status {
    const auto [src, ref] = jobs[static_cast<std::size_t>(j)];
    MosaicEdge& edge = edges[static_cast<std::size_t>(j)];
    edge.src_index = src;
    edge.ref_index = ref;
    const Clock::time_point start = Clock::now();
    auto r = pipeline.Register(*scenes[static_cast<std::size_t>(src)],
                               *scenes[static_cast<std::size_t>(ref)], options);
    (*ms)[static_cast<std::size_t>(j)] = MsSince(start);
    if (r.ok()) {
      edge.registration = std::move(*r);
    } else if (r.status().code() == StatusCode::kFailedPrecondition) {
      edge.registration.failure_reason = r.status().ToString();
    } else {
      return r.status();
    }
    return Status::Ok();
  }));
  return edges;
}

// One scan: screen, register the candidates, combine three ways.
StatusOr<std::optional<MosaicScanRecord>> EvaluateScan(const AlignmentPipeline& pipeline,
                                                       const MosaickingEvalConfig& config,
                                                       const SettingScenes& view,
                                                       const ScanBatch& batch) {
  const int n = static_cast<int>(batch.ids.size());
  std::vector<const SceneGraph*> scenes;
  for (const std::string& id : batch.ids) scenes.push_back(&view.Scene(id));
  MosaicScanRecord rec;
  rec.scan_id = batch.scan->scene_id;
  rec.room = RoomOf(view.split, batch.ids.front());
  rec.subscenes = n;

  MosaicOptions options = config.options;
  options.method = MosaicMethod::kGlobal;
  const Clock::time_point screen_start = Clock::now();
  auto screened = pipeline.ScreenMosaic(scenes, options);
  if (!screened.ok()) {
    if (screened.status().code() == StatusCode::kFailedPrecondition)
      return std::optional<MosaicScanRecord>();
    return screened.status();
  }
  rec.screen_ms = MsSince(screen_start);
  rec.score_ms = screened->pairs.score_ms;
  rec.screened_pairs = screened->pairs.screened_pairs;
  rec.candidates = static_cast<int>(screened->pairs.candidates.size());

  std::set<std::pair<int, int>> candidate_set;
  for (const ScreenedPair& c : screened->pairs.candidates) candidate_set.emplace(c.a, c.b);
  std::unordered_map<std::string, int> index_of;
  for (int i = 0; i < n; ++i) index_of[batch.ids[static_cast<std::size_t>(i)]] = i;
  for (const SubscenePair& p : view.split.pairs) {
    auto a = index_of.find(p.src_id);
    auto b = index_of.find(p.ref_id);
    if (a == index_of.end() || b == index_of.end()) continue;
    ++rec.overlapping_pairs;
    if (candidate_set.contains({std::min(a->second, b->second), std::max(a->second, b->second)}))
      ++rec.overlapping_candidates;
  }

  // The registrations: every candidate (b -> a), and for the paper's protocol every scene to the
  // origin (reused where a candidate is that pair).
  std::vector<std::pair<int, int>> jobs;  // (src, ref)
  for (const ScreenedPair& c : screened->pairs.candidates) jobs.emplace_back(c.b, c.a);
  for (int i = 1; i < n; ++i) {
    if (!candidate_set.contains({0, i})) jobs.emplace_back(i, 0);
  }
  std::vector<double> ms;
  SGALIGN_ASSIGN_OR_RETURN(
      const std::vector<MosaicEdge> edges,
      RegisterPairs(pipeline, scenes, jobs, options.registration, config.threads, &ms));
  const std::size_t num_candidates = screened->pairs.candidates.size();
  std::vector<MosaicEdge> global_edges(edges.begin(),
                                       edges.begin() + static_cast<std::ptrdiff_t>(num_candidates));
  for (std::size_t j = 0; j < num_candidates; ++j) {
    global_edges[j].screening_score = screened->pairs.candidates[j].score;
    rec.register_ms += ms[j];
    if (global_edges[j].registration.success) ++rec.registered_ok;
  }

  // global
  Clock::time_point start = Clock::now();
  SGALIGN_ASSIGN_OR_RETURN(MosaicResult global, pipeline.CombineMosaic(n, global_edges, options,
                                                                       screened->scene_centres));
  const double global_ms = MsSince(start);
  SGALIGN_ASSIGN_OR_RETURN(MosaicRunRecord global_run, Evaluate("global", global, view, batch));
  global_run.combine_ms = global_ms;
  rec.runs.push_back(std::move(global_run));
  for (const int pairs : kConsistentPairsGrid) {
    MosaicOptions variant = options;
    variant.pose_graph.min_consistent_pairs = pairs;
    SGALIGN_ASSIGN_OR_RETURN(
        MosaicResult m, pipeline.CombineMosaic(n, global_edges, variant, screened->scene_centres));
    EvidenceCell cell;
    cell.min_consistent_pairs = pairs;
    cell.kept = static_cast<int>(m.edges.size());
    for (const MosaicSceneRecord& sc : Placements(m, view, batch)) {
      cell.placed += sc.placed ? 1 : 0;
      cell.within_target += sc.within_target ? 1 : 0;
    }
    rec.evidence_grid.push_back(cell);
  }

  // global_corrupted
  std::vector<std::size_t> successful;
  for (std::size_t j = 0; j < global_edges.size(); ++j) {
    if (global_edges[j].registration.success) successful.push_back(j);
  }
  std::mt19937_64 rng(config.seed ^ std::hash<std::string>{}(rec.scan_id));
  std::shuffle(successful.begin(), successful.end(), rng);
  std::size_t bad = 0;
  if (!successful.empty() && config.corrupt_fraction > 0.0) {
    bad = std::max<std::size_t>(
        1, static_cast<std::size_t>(
               std::lround(config.corrupt_fraction * static_cast<double>(successful.size()))));
  }
  std::vector<MosaicEdge> corrupted_edges = global_edges;
  std::set<std::pair<int, int>> corrupted;
  int on_cycle = 0;
  for (std::size_t k = 0; k < bad; ++k) {
    MosaicEdge& e = corrupted_edges[successful[k]];
    e.registration.transform = Corrupted(e.registration.transform, rng);
    corrupted.emplace(e.src_index, e.ref_index);
    if (OnCycle(global_edges, successful[k], n)) ++on_cycle;
  }
  std::vector<bool> right(global_edges.size(), true);
  for (std::size_t k = 0; k < bad; ++k) right[successful[k]] = false;
  std::set<std::pair<int, int>> identifiable;
  for (std::size_t k = 0; k < bad; ++k) {
    if (DisjointPaths(global_edges, right, successful[k], n, 2) == 2)
      identifiable.emplace(global_edges[successful[k]].src_index,
                           global_edges[successful[k]].ref_index);
  }
  start = Clock::now();
  SGALIGN_ASSIGN_OR_RETURN(MosaicResult corrupt, pipeline.CombineMosaic(n, corrupted_edges, options,
                                                                        screened->scene_centres));
  const double corrupt_ms = MsSince(start);
  SGALIGN_ASSIGN_OR_RETURN(MosaicRunRecord corrupt_run,
                           Evaluate("global_corrupted", corrupt, view, batch));
  corrupt_run.combine_ms = corrupt_ms;
  corrupt_run.corrupted = static_cast<int>(bad);
  corrupt_run.corrupted_on_cycle = on_cycle;
  corrupt_run.corrupted_identifiable = static_cast<int>(identifiable.size());
  for (const MosaicEdge& e : corrupt.rejected_edges) {
    if (corrupted.contains({e.src_index, e.ref_index})) {
      ++corrupt_run.corrupted_rejected;
      if (identifiable.contains({e.src_index, e.ref_index})) ++corrupt_run.identifiable_rejected;
    } else {
      ++corrupt_run.true_rejected;
    }
  }
  rec.runs.push_back(std::move(corrupt_run));

  // to_origin
  std::vector<MosaicEdge> origin_edges;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const MosaicEdge& e = j < num_candidates ? global_edges[j] : edges[j];
    if (e.ref_index == 0) origin_edges.push_back(e);
  }
  MosaicOptions paper = options;
  paper.method = MosaicMethod::kToOrigin;
  start = Clock::now();
  SGALIGN_ASSIGN_OR_RETURN(MosaicResult to_origin,
                           pipeline.CombineMosaic(n, origin_edges, paper, {}));
  const double origin_ms = MsSince(start);
  SGALIGN_ASSIGN_OR_RETURN(MosaicRunRecord origin_run,
                           Evaluate("to_origin", to_origin, view, batch));
  origin_run.combine_ms = origin_ms;
  rec.runs.push_back(std::move(origin_run));
  return std::optional<MosaicScanRecord>(std::move(rec));
}

// The batch's mosaic with one min_consistent_pairs: which components mix rooms, and how each
// scan's sub-scenes sit relative to the first of them.
BatchCell Summarise(const MosaicResult& m, const SettingScenes& view,
                    const std::vector<std::string>& ids, const std::vector<std::string>& rooms) {
  BatchCell cell;
  cell.components = static_cast<int>(std::set<int>(m.component.begin(), m.component.end()).size());
  std::unordered_map<int, std::set<std::string>> rooms_of_component;
  std::unordered_map<std::string, std::set<int>> components_of_room;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    rooms_of_component[m.component[i]].insert(rooms[i]);
    components_of_room[rooms[i]].insert(m.component[i]);
  }
  for (const auto& [component, in] : rooms_of_component) {
    const int k = static_cast<int>(in.size());
    cell.mixed_components += k > 1 ? 1 : 0;
    cell.max_rooms_in_component = std::max(cell.max_rooms_in_component, k);
  }
  for (const auto& [room, in] : components_of_room) cell.room_parts += static_cast<int>(in.size());
  for (const MosaicEdge& e : m.edges) {
    const bool cross = rooms[static_cast<std::size_t>(e.src_index)] !=
                       rooms[static_cast<std::size_t>(e.ref_index)];
    (cross ? cell.cross_room_kept : cell.same_room_kept) += 1;
  }
  std::unordered_map<std::string, std::size_t> first_of_scan;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto [it, first] = first_of_scan.emplace(ScanOf(ids[i]), i);
    if (first) continue;
    ++cell.scan_members;
    const std::size_t r = it->second;
    if (m.component[i] != m.component[r]) continue;
    const Eigen::Matrix4f relative =
        InverseRigidTransform(m.component_poses[r]) * m.component_poses[i];
    const Eigen::Matrix4f truth = view.Pose(ids[r]) * InverseRigidTransform(view.Pose(ids[i]));
    if (RelativeTranslationErrorCm(relative, truth) <= kMosaicTargetRteCm &&
        RelativeRotationErrorDeg(relative, truth) <= kMosaicTargetRreDeg)
      ++cell.scan_within;
  }
  return cell;
}

// The first config.batch_subscenes sub-scenes as one global mosaic job: screen, register the
// candidates, combine with every grid value and the configured one.
StatusOr<MosaicBatchRecord> EvaluateBatch(const AlignmentPipeline& pipeline,
                                          const MosaickingEvalConfig& config,
                                          const SettingScenes& view,
                                          const std::vector<std::string>& ids) {
  const int n = static_cast<int>(ids.size());
  std::vector<const SceneGraph*> scenes;
  std::vector<std::string> rooms;
  for (const std::string& id : ids) {
    scenes.push_back(&view.Scene(id));
    rooms.push_back(RoomOf(view.split, id));
  }
  MosaicBatchRecord rec;
  rec.subscenes = n;
  std::set<std::string> scans;
  for (const std::string& id : ids) scans.insert(ScanOf(id));
  rec.scans = static_cast<int>(scans.size());
  rec.rooms = static_cast<int>(std::set<std::string>(rooms.begin(), rooms.end()).size());
  MosaicOptions options = config.options;
  options.method = MosaicMethod::kGlobal;
  SGALIGN_ASSIGN_OR_RETURN(MosaicScreening screened, pipeline.ScreenMosaic(scenes, options));
  rec.screened_pairs = screened.pairs.screened_pairs;
  rec.candidates = static_cast<int>(screened.pairs.candidates.size());
  std::vector<std::pair<int, int>> jobs;  // (src, ref): the later scene to the earlier
  for (const ScreenedPair& c : screened.pairs.candidates) jobs.emplace_back(c.b, c.a);
  std::vector<double> ms;
  SGALIGN_ASSIGN_OR_RETURN(
      std::vector<MosaicEdge> edges,
      RegisterPairs(pipeline, scenes, jobs, options.registration, config.threads, &ms));
  for (std::size_t j = 0; j < edges.size(); ++j) {
    edges[j].screening_score = screened.pairs.candidates[j].score;
    rec.register_ms += ms[j];
    const bool cross = rooms[static_cast<std::size_t>(edges[j].src_index)] !=
                       rooms[static_cast<std::size_t>(edges[j].ref_index)];
    rec.cross_room_candidates += cross ? 1 : 0;
    if (!edges[j].registration.success) continue;
    ++rec.registered_ok;
    rec.cross_room_registered += cross ? 1 : 0;
  }
  const auto combine = [&](int pairs) -> StatusOr<BatchCell> {
    MosaicOptions variant = options;
    variant.pose_graph.min_consistent_pairs = pairs;
    const Clock::time_point start = Clock::now();
    SGALIGN_ASSIGN_OR_RETURN(MosaicResult m,
                             pipeline.CombineMosaic(n, edges, variant, screened.scene_centres));
    BatchCell cell = Summarise(m, view, ids, rooms);
    cell.combine_ms = MsSince(start);
    cell.min_consistent_pairs = pairs;
    return cell;
  };
  for (const int pairs : kConsistentPairsGrid) {
    SGALIGN_ASSIGN_OR_RETURN(BatchCell cell, combine(pairs));
    rec.grid.push_back(cell);
  }
  SGALIGN_ASSIGN_OR_RETURN(rec.configured, combine(options.pose_graph.min_consistent_pairs));
  return rec;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

nlohmann::json IntervalJson(const Interval& i) { return nlohmann::json::array({i[0], i[1]}); }

}  // namespace

StatusOr<MosaickingEvalResult> EvaluateMosaicking(const std::filesystem::path& dataset_root,
                                                  const AlignmentPipeline& pipeline,
                                                  const MosaickingEvalConfig& config) {
  if (config.threads < 1) return InvalidArgument("mosaicking eval: threads must be >= 1");
  if (config.batch_subscenes < 0)
    return InvalidArgument("mosaicking eval: batch_subscenes must be >= 0 (got {})",
                           config.batch_subscenes);
  if (!(config.corrupt_fraction >= 0.0 && config.corrupt_fraction <= 1.0))
    return InvalidArgument("mosaicking eval: corrupt_fraction {} outside [0, 1]",
                           config.corrupt_fraction);
  SGALIGN_RETURN_IF_ERROR(ValidatePairScreeningConfig(config.options.screening));
  SGALIGN_RETURN_IF_ERROR(ValidatePoseGraphConfig(config.options.pose_graph));
  SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit split, LoadBenchmarkSplit(dataset_root, config.split));
  SGALIGN_ASSIGN_OR_RETURN(std::vector<SceneGraph> scans,
                           LoadBenchmarkScans(dataset_root, config.split));
  SettingScenes view{split, config.moved, {}};
  if (config.moved) {
    for (const SceneGraph& g : split.subscenes) {
      auto it = split.moved_transforms.find(g.scene_id);
      if (it == split.moved_transforms.end())
        return InvalidArgument("{}: sub-scene {} has no moved transform", dataset_root.string(),
                               g.scene_id);
      view.moved_scenes.push_back(TransformedSceneGraph(g, it->second));
    }
  }
  std::unordered_map<std::string, std::size_t> scan_index;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    if (!scans[i].scan_cloud || scans[i].scan_cloud->points.empty())
      return InvalidArgument("{}: scan {} has no points", dataset_root.string(), scans[i].scene_id);
    scan_index[scans[i].scene_id] = i;
  }
  std::vector<ScanBatch> batches(scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) batches[i].scan = &scans[i];
  for (const SceneGraph& g : split.subscenes) {
    auto it = scan_index.find(ScanOf(g.scene_id));
    if (it == scan_index.end())
      return InvalidArgument("{}: sub-scene {} belongs to no scan of the split",
                             dataset_root.string(), g.scene_id);
    if (!g.scan_cloud || g.scan_cloud->points.empty())
      return InvalidArgument("{}: sub-scene {} has no cloud", dataset_root.string(), g.scene_id);
    batches[it->second].ids.push_back(g.scene_id);
  }
  std::erase_if(batches, [](const ScanBatch& b) { return b.ids.size() < 2; });
  for (ScanBatch& b : batches) {
    std::sort(b.ids.begin(), b.ids.end(),
              [](const std::string& x, const std::string& y) { return IndexOf(x) < IndexOf(y); });
  }
  if (config.max_scans > 0 && batches.size() > static_cast<std::size_t>(config.max_scans))
    batches.resize(static_cast<std::size_t>(config.max_scans));

  MosaickingEvalResult result;
  result.config = config;
  result.config.progress = nullptr;
  for (std::size_t b = 0; b < batches.size(); ++b) {
    SGALIGN_ASSIGN_OR_RETURN(auto rec, EvaluateScan(pipeline, config, view, batches[b]));
    if (rec) {
      result.scans.push_back(std::move(*rec));
    } else {
      ++result.skipped_scans;
    }
    if (config.progress) config.progress(static_cast<int>(b + 1), static_cast<int>(batches.size()));
  }
  // All the batches' sub-scenes screened as one batch.
  std::vector<const SceneGraph*> all;
  std::vector<std::string> ids;
  for (const ScanBatch& b : batches) {
    for (const std::string& id : b.ids) {
      all.push_back(&view.Scene(id));
      ids.push_back(id);
    }
  }
  if (config.batch_subscenes > 0) {
    const std::vector<std::string> first(
        ids.begin(), ids.begin() + std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(ids.size()),
                                                            config.batch_subscenes));
    SGALIGN_ASSIGN_OR_RETURN(result.batch, EvaluateBatch(pipeline, config, view, first));
  }
  const auto screen_all = [&](const PairScreeningConfig& screening,
                              SplitScreeningRecord* rec) -> Status {
    MosaicOptions options = config.options;
    options.method = MosaicMethod::kGlobal;
    options.screening = screening;
    auto screened = pipeline.ScreenMosaic(all, options);
    if (!screened.ok()) return screened.status();
    rec->top_k = screening.top_k;
    rec->min_score = screening.min_score;
    rec->subscenes = static_cast<int>(all.size());
    rec->screened_pairs = screened->pairs.screened_pairs;
    rec->candidates = static_cast<int>(screened->pairs.candidates.size());
    rec->embed_ms = screened->embed_ms;
    rec->score_ms = screened->pairs.score_ms;
    std::set<std::pair<std::string, std::string>> kept;
    for (const ScreenedPair& c : screened->pairs.candidates) {
      const std::string& a = ids[static_cast<std::size_t>(c.a)];
      const std::string& b = ids[static_cast<std::size_t>(c.b)];
      if (ScanOf(a) == ScanOf(b)) ++rec->same_scan_candidates;
      kept.emplace(std::min(a, b), std::max(a, b));
    }
    const std::set<std::string> present(ids.begin(), ids.end());
    for (const SubscenePair& p : split.pairs) {
      if (!present.contains(p.src_id) || !present.contains(p.ref_id)) continue;
      ++rec->overlapping_pairs;
      if (kept.contains({std::min(p.src_id, p.ref_id), std::max(p.src_id, p.ref_id)}))
        ++rec->overlapping_candidates;
    }
    return Status::Ok();
  };
  Status s = screen_all(config.options.screening, &result.split_screening);
  if (!s.ok() && s.code() != StatusCode::kFailedPrecondition) return s;
  if (s.ok()) {
    for (int k : {1, 2, 3, 4, 6}) {
      for (float min_score : {0.5F, 0.6F, 0.7F, 0.8F, 0.9F, 2.F}) {
        SplitScreeningRecord rec;
        SGALIGN_RETURN_IF_ERROR(screen_all({k, min_score}, &rec));
        result.screening_grid.push_back(rec);
      }
    }
  }
  return result;
}

nlohmann::json MosaickingJson(const MosaickingEvalResult& result) {
  const MosaickingEvalConfig& c = result.config;
  nlohmann::json j;
  j["setting"] = c.moved ? "moved" : "same_frame";
  j["split"] = c.split;
  j["scans"] = result.scans.size();
  j["skipped_scans"] = result.skipped_scans;
  j["config"] = {
      {"top_k", c.options.screening.top_k},
      {"min_score", c.options.screening.min_score},
      {"pose_graph", c.options.pose_graph.model == PoseGraphModel::kRigid ? "6dof" : "4dof"},
      {"max_translation_residual_m", c.options.pose_graph.max_translation_residual},
      {"max_rotation_residual_deg", c.options.pose_graph.max_rotation_residual_deg},
      {"min_consistent_pairs", c.options.pose_graph.min_consistent_pairs},
      {"batch_subscenes", c.batch_subscenes},
      {"corrupt_fraction", c.corrupt_fraction},
      {"target", {{"rte_cm", kMosaicTargetRteCm}, {"rre_deg", kMosaicTargetRreDeg}}}};
  // Screening.
  std::int64_t screened = 0;
  int candidates = 0;
  int overlapping = 0;
  int found = 0;
  int registered_ok = 0;
  double score_ms = 0.0;
  double screen_ms = 0.0;
  double register_ms = 0.0;
  GroupedSums recall;
  for (const MosaicScanRecord& s : result.scans) {
    screened += s.screened_pairs;
    candidates += s.candidates;
    overlapping += s.overlapping_pairs;
    found += s.overlapping_candidates;
    registered_ok += s.registered_ok;
    score_ms += s.score_ms;
    screen_ms += s.screen_ms;
    register_ms += s.register_ms;
    recall.Add(s.room, s.overlapping_candidates, s.overlapping_pairs);
  }
  j["screening"] = {
      {"pairs_screened", screened},
      {"candidates", candidates},
      {"overlapping_pairs", overlapping},
      {"recall_of_overlapping_pairs", recall.Ratio()},
      {"recall_ci95", IntervalJson(recall.Bootstrap95())},
      {"candidates_registered", registered_ok},
      {"score_ms_per_pair", screened > 0 ? score_ms / static_cast<double>(screened) : 0.0},
      {"screen_ms_per_scan_incl_embedding",
       result.scans.empty() ? 0.0 : screen_ms / static_cast<double>(result.scans.size())},
      {"register_ms_per_candidate", candidates > 0 ? register_ms / candidates : 0.0}};

  const SplitScreeningRecord& w = result.split_screening;
  j["screening_whole_split"] = {
      {"subscenes", w.subscenes},
      {"pairs_screened", w.screened_pairs},
      {"candidates", w.candidates},
      {"same_scan_candidates", w.same_scan_candidates},
      {"overlapping_pairs", w.overlapping_pairs},
      {"overlapping_candidates", w.overlapping_candidates},
      {"recall_of_overlapping_pairs",
       w.overlapping_pairs > 0 ? static_cast<double>(w.overlapping_candidates) / w.overlapping_pairs
                               : 0.0},
      {"score_ms", w.score_ms},
      {"score_ms_per_pair",
       w.screened_pairs > 0 ? w.score_ms / static_cast<double>(w.screened_pairs) : 0.0}};

  nlohmann::json grid = nlohmann::json::array();
  for (const SplitScreeningRecord& g : result.screening_grid) {
    grid.push_back({{"top_k", g.top_k},
                    {"min_score", g.min_score},
                    {"candidates", g.candidates},
                    {"same_scan_candidates", g.same_scan_candidates},
                    {"overlapping_candidates", g.overlapping_candidates},
                    {"overlapping_pairs", g.overlapping_pairs}});
  }
  j["screening_grid"] = grid;

  for (const char* method : {"global", "global_corrupted", "to_origin"}) {
    int scenes = 0;
    int placed = 0;
    int within = 0;
    int scans_all_within = 0;
    int kept = 0;
    int rejected = 0;
    int corrupted = 0;
    int corrupted_rejected = 0;
    int corrupted_on_cycle = 0;
    int corrupted_identifiable = 0;
    int identifiable_rejected = 0;
    int true_rejected = 0;
    std::vector<double> rre;
    std::vector<double> rte;
    ReconstructionMetrics map;
    double combine_ms = 0.0;
    GroupedSums placed_ci;
    GroupedSums within_ci;
    GroupedSums f1_ci;
    for (const MosaicScanRecord& s : result.scans) {
      for (const MosaicRunRecord& r : s.runs) {
        if (r.method != method) continue;
        bool all = true;
        for (const MosaicSceneRecord& sc : r.scenes) {
          ++scenes;
          placed += sc.placed ? 1 : 0;
          within += sc.within_target ? 1 : 0;
          all = all && sc.within_target;
          if (sc.placed && sc.subscene_id != r.scenes.front().subscene_id) {
            rre.push_back(sc.rre_deg);
            rte.push_back(sc.rte_cm);
          }
          placed_ci.Add(s.room, sc.placed ? 1.0 : 0.0);
          within_ci.Add(s.room, sc.within_target ? 1.0 : 0.0);
        }
        scans_all_within += all ? 1 : 0;
        kept += r.edges_kept;
        rejected += r.edges_rejected;
        corrupted += r.corrupted;
        corrupted_rejected += r.corrupted_rejected;
        corrupted_on_cycle += r.corrupted_on_cycle;
        corrupted_identifiable += r.corrupted_identifiable;
        identifiable_rejected += r.identifiable_rejected;
        true_rejected += r.true_rejected;
        map.accuracy += r.map.accuracy;
        map.completeness += r.map.completeness;
        map.precision += r.map.precision;
        map.recall += r.map.recall;
        map.f1 += r.map.f1;
        f1_ci.Add(s.room, r.map.f1);
        combine_ms += r.combine_ms;
      }
    }
    const double k = result.scans.empty() ? 1.0 : static_cast<double>(result.scans.size());
    nlohmann::json m = {
        {"subscenes", scenes},
        {"placed", scenes > 0 ? static_cast<double>(placed) / scenes : 0.0},
        {"placed_ci95", IntervalJson(placed_ci.Bootstrap95())},
        {"within_target", scenes > 0 ? static_cast<double>(within) / scenes : 0.0},
        {"within_target_ci95", IntervalJson(within_ci.Bootstrap95())},
        {"scans_all_within_target", result.scans.empty() ? 0.0 : scans_all_within / k},
        {"rre_deg_median", Median(rre)},
        {"rte_cm_median", Median(rte)},
        {"rre_deg_mean",
         rre.empty() ? 0.0 : std::accumulate(rre.begin(), rre.end(), 0.0) / rre.size()},
        {"rte_cm_mean",
         rte.empty() ? 0.0 : std::accumulate(rte.begin(), rte.end(), 0.0) / rte.size()},
        {"map",
         {{"accuracy_m", map.accuracy / k},
          {"completeness_m", map.completeness / k},
          {"precision", map.precision / k},
          {"recall", map.recall / k},
          {"f1", map.f1 / k},
          {"f1_ci95", IntervalJson(f1_ci.Bootstrap95())}}},
        {"edges_kept", kept},
        {"edges_rejected", rejected},
        {"combine_ms_per_scan", combine_ms / k}};
    if (std::string(method) == "global_corrupted") {
      m["corrupted_edges"] = corrupted;
      m["corrupted_rejected"] = corrupted_rejected;
      m["rejection_rate"] =
          corrupted > 0 ? static_cast<double>(corrupted_rejected) / corrupted : 0.0;
      m["true_edges_rejected"] = true_rejected;
      m["corrupted_on_a_cycle"] = corrupted_on_cycle;
      m["corrupted_identifiable"] = corrupted_identifiable;
      m["identifiable_rejected"] = identifiable_rejected;
    }
    j[method] = m;
  }
  nlohmann::json per_scan = nlohmann::json::array();
  for (const MosaicScanRecord& s : result.scans) {
    nlohmann::json row = {{"scan", s.scan_id},
                          {"subscenes", s.subscenes},
                          {"candidates", s.candidates},
                          {"overlapping_pairs", s.overlapping_pairs},
                          {"overlapping_candidates", s.overlapping_candidates},
                          {"registered_ok", s.registered_ok}};
    for (const MosaicRunRecord& r : s.runs) {
      int placed = 0;
      int within = 0;
      for (const MosaicSceneRecord& sc : r.scenes) {
        placed += sc.placed ? 1 : 0;
        within += sc.within_target ? 1 : 0;
      }
      row[r.method] = {{"placed", placed},
                       {"within_target", within},
                       {"kept", r.edges_kept},
                       {"rejected", r.edges_rejected},
                       {"f1", r.map.f1}};
      if (r.method == "global_corrupted") {
        row[r.method]["corrupted"] = r.corrupted;
        row[r.method]["corrupted_on_cycle"] = r.corrupted_on_cycle;
        row[r.method]["corrupted_rejected"] = r.corrupted_rejected;
        row[r.method]["corrupted_identifiable"] = r.corrupted_identifiable;
        row[r.method]["identifiable_rejected"] = r.identifiable_rejected;
      }
    }
    per_scan.push_back(row);
  }
  j["per_scan"] = per_scan;

  nlohmann::json evidence = nlohmann::json::array();
  for (std::size_t g = 0; g < kConsistentPairsGrid.size(); ++g) {
    int scenes = 0;
    int placed = 0;
    int within = 0;
    int kept = 0;
    GroupedSums within_ci;
    for (const MosaicScanRecord& s : result.scans) {
      if (g >= s.evidence_grid.size()) continue;
      const EvidenceCell& cell = s.evidence_grid[g];
      scenes += s.subscenes;
      placed += cell.placed;
      within += cell.within_target;
      kept += cell.kept;
      within_ci.Add(s.room, cell.within_target, s.subscenes);
    }
    evidence.push_back({{"min_consistent_pairs", kConsistentPairsGrid[g]},
                        {"placed", scenes > 0 ? static_cast<double>(placed) / scenes : 0.0},
                        {"within_target", scenes > 0 ? static_cast<double>(within) / scenes : 0.0},
                        {"within_target_ci95", IntervalJson(within_ci.Bootstrap95())},
                        {"edges_kept", kept}});
  }
  j["evidence_grid"] = evidence;

  if (result.batch) {
    const MosaicBatchRecord& b = *result.batch;
    const auto cell_json = [](const BatchCell& cell) {
      return nlohmann::json{{"min_consistent_pairs", cell.min_consistent_pairs},
                            {"components", cell.components},
                            {"mixed_components", cell.mixed_components},
                            {"max_rooms_in_component", cell.max_rooms_in_component},
                            {"cross_room_edges_kept", cell.cross_room_kept},
                            {"same_room_edges_kept", cell.same_room_kept},
                            {"room_parts", cell.room_parts},
                            {"scan_members", cell.scan_members},
                            {"scan_members_within_target", cell.scan_within},
                            {"combine_ms", cell.combine_ms}};
    };
    nlohmann::json grid_json = nlohmann::json::array();
    nlohmann::json fewest = nullptr;  // the smallest grid value that keeps no edge across rooms
    for (const BatchCell& cell : b.grid) {
      grid_json.push_back(cell_json(cell));
      if (fewest.is_null() && cell.cross_room_kept == 0) fewest = cell.min_consistent_pairs;
    }
    j["batch"] = {
        {"subscenes", b.subscenes},
        {"scans", b.scans},
        {"rooms", b.rooms},
        {"pairs_screened", b.screened_pairs},
        {"candidates", b.candidates},
        {"cross_room_candidates", b.cross_room_candidates},
        {"registered_ok", b.registered_ok},
        {"cross_room_registered", b.cross_room_registered},
        {"register_ms_per_candidate", b.candidates > 0 ? b.register_ms / b.candidates : 0.0},
        {"configured", cell_json(b.configured)},
        {"grid", grid_json},
        {"fewest_pairs_without_cross_room_edges", fewest}};
  }
  return j;
}

std::string RenderMosaickingMarkdown(const nlohmann::json& report) {
  if (!report.contains("mosaicking")) return {};
  const nlohmann::json& m = report["mosaicking"];
  const nlohmann::json& sc = m["screening"];
  std::string md = fmt::format(
      "\n## Global mosaicking ({} split, {} setting, {} scans)\n\n"
      "Screening: {} pairs scored, {} candidates registered ({} succeeded); recall of the "
      "split's overlapping pairs {:.3f} [{:.3f}, {:.3f}]; {:.4f} ms per pair scored.\n\n",
      m["split"].get<std::string>(), m["setting"].get<std::string>(), m["scans"].get<int>(),
      sc["pairs_screened"].get<std::int64_t>(), sc["candidates"].get<int>(),
      sc["candidates_registered"].get<int>(), sc["recall_of_overlapping_pairs"].get<double>(),
      sc["recall_ci95"][0].get<double>(), sc["recall_ci95"][1].get<double>(),
      sc["score_ms_per_pair"].get<double>());
  const nlohmann::json& w = m["screening_whole_split"];
  md += fmt::format(
      "All {} sub-scenes screened as one batch: {} pairs scored in {:.0f} ms ({:.4f} ms per pair), "
      "{} candidates ({} within one scan), recall of the overlapping pairs {} of {}.\n\n",
      w["subscenes"].get<int>(), w["pairs_screened"].get<std::int64_t>(),
      w["score_ms"].get<double>(), w["score_ms_per_pair"].get<double>(), w["candidates"].get<int>(),
      w["same_scan_candidates"].get<int>(), w["overlapping_candidates"].get<int>(),
      w["overlapping_pairs"].get<int>());
  md +=
      "| method | placed | within 5 cm / 2 deg | scans all within | RRE med (deg) | RTE med (cm) "
      "| Acc (m) | Comp (m) | F1 | kept | rejected |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const char* method : {"global", "global_corrupted", "to_origin"}) {
    const nlohmann::json& r = m[method];
    md += fmt::format(
        "| {} | {:.3f} | {:.3f} [{:.3f}, {:.3f}] | {:.3f} | {:.2f} | {:.2f} | {:.3f} | {:.3f} | "
        "{:.3f} | {} | {} |\n",
        method, r["placed"].get<double>(), r["within_target"].get<double>(),
        r["within_target_ci95"][0].get<double>(), r["within_target_ci95"][1].get<double>(),
        r["scans_all_within_target"].get<double>(), r["rre_deg_median"].get<double>(),
        r["rte_cm_median"].get<double>(), r["map"]["accuracy_m"].get<double>(),
        r["map"]["completeness_m"].get<double>(), r["map"]["f1"].get<double>(),
        r["edges_kept"].get<int>(), r["edges_rejected"].get<int>());
  }
  const nlohmann::json& c = m["global_corrupted"];
  md += fmt::format(
      "\nWrong edges ({:.0f} % of the successful edges of each scan, at least one): {} of {} "
      "rejected (rate {:.3f}); {} of them lay on a cycle of the scan's edges (a wrong edge on no "
      "cycle cannot be detected); {} true edges rejected with them. {} wrong edges were "
      "identifiable (two edge-disjoint paths of right edges join their ends; on a single loop any "
      "of its edges may be the wrong one): {} of them rejected.\n",
      100.0 * m["config"]["corrupt_fraction"].get<double>(), c["corrupted_rejected"].get<int>(),
      c["corrupted_edges"].get<int>(), c["rejection_rate"].get<double>(),
      c["corrupted_on_a_cycle"].get<int>(), c["true_edges_rejected"].get<int>(),
      c.value("corrupted_identifiable", 0), c.value("identifiable_rejected", 0));
  if (m.contains("evidence_grid")) {
    md +=
        "\nThe global mosaics again with each `min_consistent_pairs` (the same registrations):\n\n"
        "| min consistent pairs | placed | within 5 cm / 2 deg | edges kept |\n"
        "|---|---|---|---|\n";
    for (const nlohmann::json& g : m["evidence_grid"]) {
      md += fmt::format("| {} | {:.3f} | {:.3f} [{:.3f}, {:.3f}] | {} |\n",
                        g["min_consistent_pairs"].get<int>(), g["placed"].get<double>(),
                        g["within_target"].get<double>(), g["within_target_ci95"][0].get<double>(),
                        g["within_target_ci95"][1].get<double>(), g["edges_kept"].get<int>());
    }
  }
  if (m.contains("batch")) {
    const nlohmann::json& b = m["batch"];
    md += fmt::format(
        "\nOne batch of {} sub-scenes ({} scans of {} rooms): {} pairs screened, {} candidates "
        "({} between rooms), {} registered ({} between rooms).\n\n"
        "| min consistent pairs | components | mixing rooms | most rooms in one | edges kept "
        "across rooms | within rooms | room parts | of a scan, within 5 cm / 2 deg of its "
        "first |\n|---|---|---|---|---|---|---|---|\n",
        b["subscenes"].get<int>(), b["scans"].get<int>(), b["rooms"].get<int>(),
        b["pairs_screened"].get<std::int64_t>(), b["candidates"].get<int>(),
        b["cross_room_candidates"].get<int>(), b["registered_ok"].get<int>(),
        b["cross_room_registered"].get<int>());
    std::vector<nlohmann::json> rows(b["grid"].begin(), b["grid"].end());
    rows.push_back(b["configured"]);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const nlohmann::json& g = rows[r];
      md += fmt::format("| {}{} | {} | {} | {} | {} | {} | {} | {} of {} |\n",
                        g["min_consistent_pairs"].get<int>(),
                        r + 1 == rows.size() ? " (configured)" : "", g["components"].get<int>(),
                        g["mixed_components"].get<int>(), g["max_rooms_in_component"].get<int>(),
                        g["cross_room_edges_kept"].get<int>(), g["same_room_edges_kept"].get<int>(),
                        g["room_parts"].get<int>(), g["scan_members_within_target"].get<int>(),
                        g["scan_members"].get<int>());
    }
  }
  return md;
}

}  // namespace sgalign

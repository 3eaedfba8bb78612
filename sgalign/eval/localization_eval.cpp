#include "sgalign/eval/localization_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/eval/bootstrap.h"
#include "sgalign/geometry/metrics/registration_metrics.h"

namespace sgalign {
namespace {

// "<scan>_<k>" -> "<scan>".
std::string ScanOf(const std::string& subscene_id) {
  const std::size_t cut = subscene_id.rfind('_');
  return cut == std::string::npos ? subscene_id : subscene_id.substr(0, cut);
}

// 1-based position of `id` among the candidates, 0 when absent.
int RankOf(const NodeMatch& match, std::int32_t id) {
  for (std::size_t i = 0; i < match.candidates.size(); ++i) {
    if (match.candidates[i].ref_id == id) return static_cast<int>(i) + 1;
  }
  return 0;
}

// The inverse of a rigid transform: [R^T, -R^T t].
Eigen::Matrix4f RigidInverse(const Eigen::Matrix4f& t) {
  Eigen::Matrix4f out = Eigen::Matrix4f::Identity();
  const Eigen::Matrix3f r = t.topLeftCorner<3, 3>();
  out.topLeftCorner<3, 3>() = r.transpose();
  out.topRightCorner<3, 1>() = -r.transpose() * t.topRightCorner<3, 1>();
  return out;
}

struct Job {
  LocalizationScenario scenario = LocalizationScenario::kUnchanged;
  const SceneGraph* source = nullptr;
  const SceneGraph* map = nullptr;
  std::string room;
  bool moved = false;
  std::optional<Eigen::Matrix4f> place;  // applied to the source before it is localised
  Eigen::Matrix4f truth = Eigen::Matrix4f::Identity();  // the source as localised -> the map
  // The anchors when given ((iii)); otherwise the source's objects that are objects of the map.
  std::optional<std::unordered_set<std::int32_t>> anchors;
  double overlap = 0.0;
};

StatusOr<LocalizationRecord> EvaluateOne(const AlignmentPipeline& pipeline, const Job& job,
                                         const LocalizationEvalConfig& config) {
  LocalizationRecord rec;
  rec.scenario = job.scenario;
  rec.subscene_id = job.source->scene_id;
  rec.map_id = job.map->scene_id;
  rec.room = job.room;
  rec.moved = job.moved;
  rec.overlap = job.overlap;
  rec.map_objects = static_cast<int>(job.map->objects.size());
  const Eigen::Matrix4f& gt = job.truth;
  SceneGraph placed;
  const SceneGraph* scan = job.source;
  if (job.place) {
    placed = TransformedSceneGraph(*job.source, *job.place);
    scan = &placed;
  }
  LocalizeOptions options = config.options;
  options.top_k = std::max(1, rec.map_objects);
  auto localized = Localize(pipeline, *scan, *job.map, options);
  if (!localized.ok()) {
    if (localized.status().code() != StatusCode::kFailedPrecondition) {
      return localized.status().WithContext(rec.subscene_id + " in " + rec.map_id);
    }
    rec.rejected = true;
    return rec;
  }
  const LocalizationResult& r = *localized;
  std::unordered_set<std::int32_t> map_ids;
  for (const SceneObject& o : job.map->objects) map_ids.insert(o.id);
  const std::unordered_set<std::int32_t>& anchors = job.anchors ? *job.anchors : map_ids;
  std::unordered_map<std::int32_t, const NodeMatch*> plain;
  for (const NodeMatch& m : r.alignment.trace.similarity_matches) plain[m.src_id] = &m;
  for (const NodeMatch& m : r.alignment.matches) {
    if (!anchors.contains(m.src_id)) continue;
    rec.ranks.push_back(RankOf(m, m.src_id));
    const auto p = plain.find(m.src_id);
    rec.similarity_ranks.push_back(p == plain.end() ? 0 : RankOf(*p->second, m.src_id));
  }
  for (const AssignedMatch& a : r.alignment.assignment) {
    ++rec.assigned;
    rec.assigned_correct += a.src_id == a.ref_id ? 1 : 0;
  }
  rec.scan_objects = r.scan_objects;
  rec.verified = r.alignment.verified;
  rec.localized = r.localized;
  rec.seed = std::string(RegistrationSeedName(r.registration.seed));
  rec.scan_coverage = r.scan_coverage;
  rec.xi = r.alignment.alignment_score;
  rec.ms = r.elapsed_ms;
  rec.map_refined = r.map_refined;
  rec.map_fitness = r.map_fitness;
  std::vector<Eigen::Vector3f> points;
  for (const SceneObject& o : scan->objects) {
    points.insert(points.end(), o.points.xyz.begin(), o.points.xyz.end());
  }
  rec.registration_success = r.registration.success;
  rec.registration_fitness = r.registration_map_fitness;
  if (r.registration.success) {
    rec.registration_rmse = GroundTruthRmse(points, r.registration.transform, gt);
  }
  rec.refinement_ran = r.refinement_ran;
  rec.refined_fitness = r.refined_fitness;
  if (r.refinement_ran) rec.refined_rmse = GroundTruthRmse(points, r.refined_pose, gt);
  if (r.localized) {
    rec.rre_deg = RelativeRotationErrorDeg(r.pose, gt);
    rec.rte_cm = RelativeTranslationErrorCm(r.pose, gt);
    rec.rmse = GroundTruthRmse(points, r.pose, gt);
    rec.registered = rec.rmse < kRegistrationRecallRmse;
  }
  return rec;
}

// A rescan of the split with its reference scan (both whole) and what 3RScan.json says of it.
struct RescanPair {
  const SceneGraph* reference = nullptr;
  const SceneGraph* rescan = nullptr;
  std::shared_ptr<const RescanInfo> info;
};

StatusOr<std::vector<RescanPair>> SplitRescans(
    const std::filesystem::path& root, const LocalizationEvalConfig& config,
    const std::unordered_map<std::string, const SceneGraph*>& scan_by_id) {
  SGALIGN_ASSIGN_OR_RETURN(const std::vector<ScanIndexEntry> index, LoadScanIndex(root));
  std::vector<RescanPair> out;
  for (const ScanIndexEntry& e : index) {
    if (e.split != config.split) continue;
    for (const RescanInfo& r : e.rescans) {
      const auto ref = scan_by_id.find(e.reference_id);
      const auto res = scan_by_id.find(r.scan_id);
      if (ref == scan_by_id.end() || res == scan_by_id.end()) {
        return InvalidArgument("{}: rescan {} of {} is not among the {} split's scans",
                               root.string(), r.scan_id, e.reference_id, config.split);
      }
      out.push_back({ref->second, res->second, std::make_shared<const RescanInfo>(r)});
    }
  }
  if (config.max_rescans > 0 && static_cast<int>(out.size()) > config.max_rescans) {
    out.resize(static_cast<std::size_t>(config.max_rescans));
  }
  return out;
}

// (i): each sub-scene against its whole scan, as stored (the scan's frame).
StatusOr<std::vector<Job>> UnchangedJobs(
    const BenchmarkSplit& split,
    const std::unordered_map<std::string, const SceneGraph*>& scan_by_id,
    const LocalizationEvalConfig& config) {
  std::size_t count = split.subscenes.size();
  if (config.max_subscenes > 0) count = std::min<std::size_t>(count, config.max_subscenes);
  std::vector<Job> out;
  for (std::size_t i = 0; i < count; ++i) {
    const SceneGraph& sub = split.subscenes[i];
    const auto it = scan_by_id.find(ScanOf(sub.scene_id));
    if (it == scan_by_id.end()) {
      return NotFound("sub-scene {}: its scan {} is not in the {} split's scans", sub.scene_id,
                      ScanOf(sub.scene_id), config.split);
    }
    out.push_back({LocalizationScenario::kUnchanged, &sub, it->second, RoomOf(split, sub.scene_id),
                   false, std::nullopt, Eigen::Matrix4f::Identity(), std::nullopt, 1.0});
  }
  return out;
}

// Every object point of a scene, mapped by `t`.
std::vector<Eigen::Vector3f> ObjectPoints(const SceneGraph& g, const Eigen::Matrix4f& t) {
  std::vector<Eigen::Vector3f> out;
  const Eigen::Matrix3f r = t.topLeftCorner<3, 3>();
  const Eigen::Vector3f shift = t.topRightCorner<3, 1>();
  for (const SceneObject& o : g.objects) {
    for (const Eigen::Vector3f& p : o.points.xyz) out.emplace_back(r * p + shift);
  }
  return out;
}

// (iii): each sub-scene of a rescan against each sub-scene of its reference scan that it overlaps
// (header: the share of its object points near a reference point under the true transform in
// [0.1, 0.9], at least one anchor); the source placed in the reference's frame.
std::vector<Job> ChangedLocalJobs(const BenchmarkSplit& split,
                                  const std::vector<RescanPair>& rescans) {
  std::unordered_map<std::string, std::vector<const SceneGraph*>> subscenes_of;
  for (const SceneGraph& s : split.subscenes) subscenes_of[ScanOf(s.scene_id)].push_back(&s);
  const auto of = [&](const std::string& scan) {
    const auto it = subscenes_of.find(scan);
    return it == subscenes_of.end() ? std::vector<const SceneGraph*>{} : it->second;
  };
  const float d2 = kChangedLocalOverlapDistance * kChangedLocalOverlapDistance;
  std::unordered_map<const SceneGraph*, std::shared_ptr<const PointKdTree>> trees;
  std::vector<Job> out;
  for (const RescanPair& r : rescans) {
    for (const SceneGraph* q : of(r.reference->scene_id)) {
      auto& tree = trees[q];
      if (!tree)
        tree = std::make_shared<const PointKdTree>(ObjectPoints(*q, Eigen::Matrix4f::Identity()));
      std::unordered_map<std::int32_t, std::size_t> ref_points;
      for (const SceneObject& o : q->objects) ref_points[o.id] = o.points.xyz.size();
      for (const SceneGraph* s : of(r.rescan->scene_id)) {
        std::unordered_set<std::int32_t> anchors;
        for (const SceneObject& o : s->objects) {
          const auto it = ref_points.find(o.id);
          if (o.id > 0 && it != ref_points.end() &&
              std::min(it->second, o.points.xyz.size()) >=
                  static_cast<std::size_t>(kMinAnchorPoints))
            anchors.insert(o.id);
        }
        if (anchors.empty()) continue;
        const std::vector<Eigen::Vector3f> points = ObjectPoints(*s, r.info->to_reference);
        if (points.empty() || tree->empty()) continue;
        std::size_t seen = 0;
        for (const Eigen::Vector3f& p : points) seen += tree->NearestWithin(p, d2) ? 1 : 0;
        const double overlap = static_cast<double>(seen) / static_cast<double>(points.size());
        if (overlap < 0.1 || overlap > 0.9) continue;
        out.push_back({LocalizationScenario::kChangedLocal, s, q, r.reference->scene_id, false,
                       r.info->to_reference, Eigen::Matrix4f::Identity(), std::move(anchors),
                       overlap});
      }
    }
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

// MRR and Hits@1..5 of per-anchor ranks (0 = not ranked), with the interval sums by room.
struct RankSummary {
  long anchors = 0;
  double rr = 0.0;
  std::array<long, 5> hits{};
  GroupedSums rr_by_room, hits1_by_room;

  void Add(const std::vector<int>& ranks, const std::string& room) {
    for (int r : ranks) {
      ++anchors;
      const double rr_one = r > 0 ? 1.0 / r : 0.0;
      rr += rr_one;
      rr_by_room.Add(room, rr_one);
      hits1_by_room.Add(room, r == 1 ? 1.0 : 0.0);
      for (int k = 0; k < 5; ++k)
        hits[static_cast<std::size_t>(k)] += (r > 0 && r <= k + 1) ? 1 : 0;
    }
  }
  nlohmann::json Json(bool intervals) const {
    const double n = anchors > 0 ? static_cast<double>(anchors) : 1.0;
    nlohmann::json j = {{"mrr", rr / n}};
    nlohmann::json h = nlohmann::json::array();
    for (long x : hits) h.push_back(static_cast<double>(x) / n);
    j["hits"] = h;
    if (intervals) {
      const Interval a = rr_by_room.Bootstrap95();
      const Interval b = hits1_by_room.Bootstrap95();
      j["mrr_ci95"] = {a[0], a[1]};
      j["hits1_ci95"] = {b[0], b[1]};
    }
    return j;
  }
};

// The refinement's decision replayed at other thresholds: RR and the refined share.
nlohmann::json RefinementGrid(const std::vector<const LocalizationRecord*>& records,
                              const MapRefinementConfig& config) {
  nlohmann::json grid = nlohmann::json::array();
  if (!config.enabled) return grid;
  for (const float run_below : {0.7F, 0.8F, 0.85F, 0.9F, 0.95F, 0.98F, 1.01F}) {
    if (run_below > config.run_below_fitness) continue;  // the refinement did not run there
    for (const float gain : {0.F, 0.02F, 0.05F, 0.1F}) {
      for (const float min_fitness : {0.5F, 0.8F, 0.9F, 0.95F}) {
        int registered = 0, refined = 0, wrong = 0;
        for (const LocalizationRecord* r : records) {
          if (r->rejected) continue;
          const bool runs = r->refinement_ran &&
                            (!r->registration_success || r->registration_fitness < run_below);
          // The registration's own min_fitness (0.2 by default) bounds it from below too.
          const bool take =
              runs && r->refined_fitness >= std::max(min_fitness, 0.2F) &&
              (!r->registration_success || r->refined_fitness > r->registration_fitness + gain);
          refined += take ? 1 : 0;
          const bool placed = take || r->registration_success;
          const bool ok =
              take ? r->refined_rmse < kRegistrationRecallRmse
                   : r->registration_success && r->registration_rmse < kRegistrationRecallRmse;
          registered += ok ? 1 : 0;
          wrong += placed && !ok ? 1 : 0;
        }
        const double n = records.empty() ? 1.0 : static_cast<double>(records.size());
        grid.push_back({{"run_below_fitness", run_below},
                        {"min_gain", gain},
                        {"min_fitness", min_fitness},
                        {"rr", registered / n},
                        {"localized_wrong", wrong / n},
                        {"map_refined", refined / n}});
      }
    }
  }
  return grid;
}

nlohmann::json SettingJson(const std::vector<const LocalizationRecord*>& records) {
  RankSummary verified, similarity;
  long assigned = 0, correct = 0, anchors = 0;
  int rejected = 0, verified_pairs = 0, localized = 0, registered = 0, refined = 0, wrong = 0;
  std::vector<double> rre, rte, ms, coverage, xi;
  std::map<std::string, int> seeds;
  GroupedSums rr_by_room;
  for (const LocalizationRecord* r : records) {
    if (r->rejected) {
      ++rejected;
      rr_by_room.Add(r->room, 0.0);
      continue;
    }
    verified.Add(r->ranks, r->room);
    similarity.Add(r->similarity_ranks, r->room);
    anchors += static_cast<long>(r->ranks.size());
    assigned += r->assigned;
    correct += r->assigned_correct;
    verified_pairs += r->verified ? 1 : 0;
    coverage.push_back(r->scan_coverage);
    xi.push_back(r->xi);
    ms.push_back(r->ms);
    rr_by_room.Add(r->room, r->registered ? 1.0 : 0.0);
    if (r->localized) {
      ++localized;
      ++seeds[r->seed];
      rre.push_back(r->rre_deg);
      rte.push_back(r->rte_cm);
    }
    registered += r->registered ? 1 : 0;
    refined += r->map_refined ? 1 : 0;
    wrong += r->localized && !r->registered ? 1 : 0;
  }
  const double pairs = records.empty() ? 1.0 : static_cast<double>(records.size());
  nlohmann::json j = verified.Json(true);
  j["pairs"] = records.size();
  j["anchors"] = anchors;
  j["rejected"] = rejected;
  j["similarity"] = similarity.Json(false);
  j["assignment"] = {
      {"precision",
       assigned > 0 ? static_cast<double>(correct) / static_cast<double>(assigned) : 0.0},
      {"recall", anchors > 0 ? static_cast<double>(correct) / static_cast<double>(anchors) : 0.0}};
  j["verified"] = verified_pairs / pairs;
  j["localized"] = localized / pairs;
  j["rr"] = registered / pairs;
  j["localized_wrong"] = wrong / pairs;
  const Interval rr_ci = rr_by_room.Bootstrap95();
  j["rr_ci95"] = {rr_ci[0], rr_ci[1]};
  j["rre_deg_mean"] = Mean(rre);
  j["rre_deg_median"] = Median(rre);
  j["rte_cm_mean"] = Mean(rte);
  j["rte_cm_median"] = Median(rte);
  j["seeds"] = seeds;
  j["map_refined"] = refined / pairs;
  j["scan_coverage"] = Mean(coverage);
  j["xi"] = Mean(xi);
  j["ms_mean"] = Mean(ms);
  j["ms_median"] = Median(ms);
  return j;
}

}  // namespace

StatusOr<LocalizationEvalResult> EvaluateLocalization(const std::filesystem::path& dataset_root,
                                                      const AlignmentPipeline& pipeline,
                                                      const LocalizationEvalConfig& config) {
  if (!config.same_frame && !config.moved) {
    return InvalidArgument("localization eval: no frame setting (same_frame, moved) chosen");
  }
  if (config.scenarios.empty()) {
    return InvalidArgument(
        "localization eval: no scenario (unchanged, changed_scan, changed_local) chosen");
  }
  if (config.max_subscenes < 0 || config.max_rescans < 0 || config.threads < 1) {
    return InvalidArgument(
        "localization eval: max_subscenes {} and max_rescans {} must be >= 0, threads {} >= 1",
        config.max_subscenes, config.max_rescans, config.threads);
  }
  BenchmarkLoadOptions load;
  load.keep_scan_cloud = false;  // objects' points only: the map has no use for the whole cloud
  SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit split, LoadBenchmarkSplit(dataset_root, config.split,
                                                                    GraphSet::kGroundTruth, load));
  SGALIGN_ASSIGN_OR_RETURN(std::vector<SceneGraph> scans,
                           LoadBenchmarkScans(dataset_root, config.split, load));
  std::unordered_map<std::string, const SceneGraph*> scan_by_id;
  for (const SceneGraph& s : scans) scan_by_id[s.scene_id] = &s;
  const auto chosen = [&](LocalizationScenario s) {
    return std::find(config.scenarios.begin(), config.scenarios.end(), s) != config.scenarios.end();
  };
  std::vector<RescanPair> rescans;
  if (chosen(LocalizationScenario::kChangedScan) || chosen(LocalizationScenario::kChangedLocal)) {
    SGALIGN_ASSIGN_OR_RETURN(rescans, SplitRescans(dataset_root, config, scan_by_id));
  }

  std::vector<Job> jobs;
  for (const LocalizationScenario scenario : config.scenarios) {
    std::vector<Job> sources;  // in the map's frame (same_frame)
    if (scenario == LocalizationScenario::kUnchanged) {
      SGALIGN_ASSIGN_OR_RETURN(sources, UnchangedJobs(split, scan_by_id, config));
    } else if (scenario == LocalizationScenario::kChangedScan) {
      for (const RescanPair& r : rescans) {
        sources.push_back({scenario, r.rescan, r.reference, r.reference->scene_id, false,
                           r.info->to_reference, Eigen::Matrix4f::Identity(), std::nullopt, 0.0});
      }
    } else {
      sources = ChangedLocalJobs(split, rescans);
    }
    for (const bool moved : {false, true}) {
      if ((moved && !config.moved) || (!moved && !config.same_frame)) continue;
      for (Job job : sources) {
        job.moved = moved;
        if (moved && scenario == LocalizationScenario::kUnchanged) {
          const auto it = split.moved_transforms.find(job.source->scene_id);
          if (it == split.moved_transforms.end()) {
            return NotFound("no moved transform for sub-scene {}", job.source->scene_id);
          }
          job.place = it->second;
          job.truth = RigidInverse(it->second);
        } else if (moved) {
          // The rescan's own frame, as stored: the truth is the transform the same-frame
          // setting applies.
          job.truth = *job.place;
          job.place.reset();
        }
        jobs.push_back(std::move(job));
      }
    }
  }

  LocalizationEvalResult out;
  out.config = config;
  out.records.resize(jobs.size());
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  Status failure;
  int done = 0;
  const auto work = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= jobs.size()) return;
      auto rec = EvaluateOne(pipeline, jobs[k], config);
      std::lock_guard lock(mu);
      if (!rec.ok()) {
        if (failure.ok()) failure = rec.status();
        next = jobs.size();
        return;
      }
      out.records[k] = std::move(*rec);
      ++done;
      if (config.progress) config.progress(done, static_cast<int>(jobs.size()));
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < config.threads; ++t) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
  SGALIGN_RETURN_IF_ERROR(failure);
  return out;
}

std::string_view LocalizationScenarioName(LocalizationScenario scenario) {
  switch (scenario) {
    case LocalizationScenario::kUnchanged:
      return "unchanged";
    case LocalizationScenario::kChangedScan:
      return "changed_scan";
    case LocalizationScenario::kChangedLocal:
      return "changed_local";
  }
  return "unchanged";
}

StatusOr<LocalizationScenario> ParseLocalizationScenario(std::string_view name) {
  for (const LocalizationScenario s : kLocalizationScenarios) {
    if (LocalizationScenarioName(s) == name) return s;
  }
  return InvalidArgument(
      "unknown localization scenario '{}' (expected unchanged, changed_scan or changed_local)",
      name);
}

nlohmann::json LocalizationJson(const LocalizationEvalResult& result) {
  nlohmann::json j;
  j["split"] = result.config.split;
  const MapRefinementConfig& refinement = result.config.options.refinement;
  j["refinement"] = {{"enabled", refinement.enabled},
                     {"schedule", refinement.schedule},
                     {"inlier_distance", refinement.inlier_distance},
                     {"min_gain", refinement.min_gain},
                     {"min_fitness", refinement.min_fitness},
                     {"run_below_fitness", refinement.run_below_fitness}};
  j["max_subscenes"] = result.config.max_subscenes;
  j["max_rescans"] = result.config.max_rescans;
  j["scenarios"] = nlohmann::json::array();
  for (const LocalizationScenario scenario : result.config.scenarios) {
    std::vector<const LocalizationRecord*> same, moved;
    for (const LocalizationRecord& r : result.records) {
      if (r.scenario == scenario) (r.moved ? moved : same).push_back(&r);
    }
    const std::string name(LocalizationScenarioName(scenario));
    j["scenarios"].push_back(name);
    // Scenario (i) at the top level, as before (ii) and (iii) existed.
    nlohmann::json& at = scenario == LocalizationScenario::kUnchanged ? j : j[name];
    at["pairs"] = std::max(same.size(), moved.size());
    if (scenario == LocalizationScenario::kUnchanged) j["subscenes"] = at["pairs"];
    if (!same.empty()) {
      at["same_frame"] = SettingJson(same);
      at["same_frame"]["refinement_grid"] = RefinementGrid(same, refinement);
    }
    if (!moved.empty()) {
      at["moved"] = SettingJson(moved);
      at["moved"]["refinement_grid"] = RefinementGrid(moved, refinement);
    }
    switch (scenario) {
      case LocalizationScenario::kUnchanged:
        at["paper"] = {
            {"setting", "Table 7 (i): local scene on its prior map, no changes (real 3RScan)"},
            {"mrr", kPaperLocalizationMrr},
            {"hits", kPaperLocalizationHits},
            {"pairs", kPaperLocalizationPairs}};
        break;
      case LocalizationScenario::kChangedScan:
        at["paper"] = {{"setting", "Table 7 (ii): scene on a prior map with changes (real 3RScan)"},
                       {"mrr", kPaperChangedScanMrr},
                       {"hits", kPaperChangedScanHits},
                       {"pairs", kPaperChangedScanPairs}};
        break;
      case LocalizationScenario::kChangedLocal:
        at["paper"] = {
            {"setting",
             "Table 7 (iii): local scene on a local prior map with changes (real 3RScan)"},
            {"mrr", kPaperChangedLocalMrr},
            {"hits", kPaperChangedLocalHits},
            {"pairs", kPaperChangedLocalPairs}};
        break;
    }
  }
  nlohmann::json per = nlohmann::json::array();
  for (const LocalizationRecord& r : result.records) {
    per.push_back({{"scenario", LocalizationScenarioName(r.scenario)},
                   {"subscene", r.subscene_id},
                   {"map", r.map_id},
                   {"moved", r.moved},
                   {"overlap", r.overlap},
                   {"rejected", r.rejected},
                   {"scan_objects", r.scan_objects},
                   {"map_objects", r.map_objects},
                   {"ranks", r.ranks},
                   {"localized", r.localized},
                   {"seed", r.seed},
                   {"map_refined", r.map_refined},
                   {"map_fitness", r.map_fitness},
                   {"registration_fitness", r.registration_fitness},
                   {"registration_rmse", r.registration_rmse},
                   {"refined_fitness", r.refined_fitness},
                   {"refined_rmse", r.refined_rmse},
                   {"rre_deg", r.rre_deg},
                   {"rte_cm", r.rte_cm},
                   {"rmse", r.rmse},
                   {"ms", r.ms}});
  }
  j["per_subscene"] = per;
  return j;
}

namespace {

// A scenario's section of the report: scenario (i) is the top level.
const nlohmann::json* ScenarioJson(const nlohmann::json& l, LocalizationScenario scenario) {
  if (scenario == LocalizationScenario::kUnchanged) {
    return l.contains("same_frame") || l.contains("moved") ? &l : nullptr;
  }
  const std::string name(LocalizationScenarioName(scenario));
  return l.contains(name) ? &l[name] : nullptr;
}

constexpr std::array<const char*, 3> kScenarioRows = {"(i) local scene in its whole scan",
                                                      "(ii) rescan on its reference scan",
                                                      "(iii) local rescan on a local reference"};

}  // namespace

std::string RenderLocalizationMarkdown(const nlohmann::json& report) {
  if (!report.contains("localization")) return {};
  const nlohmann::json& l = report["localization"];
  std::string md = fmt::format(
      "\n## Localisation in a prior map ({} split; the paper's Table 7)\n\n"
      "(i) each sub-scene against the scene graph of its entire scan (no changes); (ii) each "
      "rescan, whole, against its reference scan (a map with changes); (iii) each sub-scene of a "
      "rescan against each sub-scene of its reference that it overlaps (a local map with "
      "changes). Node matching ranks every map object for each anchor (candidates: the map's "
      "objects); registration is the pose the localize job returns.\n\n",
      l["split"].get<std::string>());
  md += "| scenario | setting | pairs | MRR | Hits@1 | Hits@2 | Hits@3 | Hits@4 | Hits@5 |\n";
  md += "|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < kLocalizationScenarios.size(); ++k) {
    const nlohmann::json* sj = ScenarioJson(l, kLocalizationScenarios[k]);
    if (sj == nullptr) continue;
    if (sj->contains("paper")) {
      const nlohmann::json& p = (*sj)["paper"];
      md += fmt::format(
          "| {} | paper (real 3RScan) | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} "
          "|\n",
          kScenarioRows[k], p["pairs"].get<int>(), p["mrr"].get<double>(),
          p["hits"][0].get<double>(), p["hits"][1].get<double>(), p["hits"][2].get<double>(),
          p["hits"][3].get<double>(), p["hits"][4].get<double>());
    }
    for (const char* setting : {"same_frame", "moved"}) {
      if (!sj->contains(setting)) continue;
      const nlohmann::json& s = (*sj)[setting];
      for (const bool plain : {false, true}) {
        const nlohmann::json& r = plain ? s["similarity"] : s;
        md += fmt::format(
            "| {} | {}, {} | {} | {:.3f}{} | {:.3f}{} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n",
            kScenarioRows[k], setting,
            plain ? "similarity ranking" : "verified ranking (the answer)", s["pairs"].get<int>(),
            r["mrr"].get<double>(),
            plain ? std::string()
                  : fmt::format(" [{:.3f}, {:.3f}]", s["mrr_ci95"][0].get<double>(),
                                s["mrr_ci95"][1].get<double>()),
            r["hits"][0].get<double>(),
            plain ? std::string()
                  : fmt::format(" [{:.3f}, {:.3f}]", s["hits1_ci95"][0].get<double>(),
                                s["hits1_ci95"][1].get<double>()),
            r["hits"][1].get<double>(), r["hits"][2].get<double>(), r["hits"][3].get<double>(),
            r["hits"][4].get<double>());
      }
    }
  }
  md +=
      "\n| scenario | setting | localised | localised wrongly | RR (RMSE < 0.2 m) | RRE mean / "
      "median (deg) | RTE mean / median (cm) | verified | scan coverage | xi | assignment P / R | "
      "map refined | ms mean / median |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < kLocalizationScenarios.size(); ++k) {
    const nlohmann::json* sj = ScenarioJson(l, kLocalizationScenarios[k]);
    if (sj == nullptr) continue;
    for (const char* setting : {"same_frame", "moved"}) {
      if (!sj->contains(setting)) continue;
      const nlohmann::json& s = (*sj)[setting];
      md += fmt::format(
          "| {} | {} | {:.3f} | {:.3f} | {:.3f} [{:.3f}, {:.3f}] | {:.2f} / {:.2f} | {:.2f} / "
          "{:.2f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} / {:.3f} | {:.3f} | {:.0f} / {:.0f} |\n",
          kScenarioRows[k], setting, s["localized"].get<double>(),
          s["localized_wrong"].get<double>(), s["rr"].get<double>(), s["rr_ci95"][0].get<double>(),
          s["rr_ci95"][1].get<double>(), s["rre_deg_mean"].get<double>(),
          s["rre_deg_median"].get<double>(), s["rte_cm_mean"].get<double>(),
          s["rte_cm_median"].get<double>(), s["verified"].get<double>(),
          s["scan_coverage"].get<double>(), s["xi"].get<double>(),
          s["assignment"]["precision"].get<double>(), s["assignment"]["recall"].get<double>(),
          s["map_refined"].get<double>(), s["ms_mean"].get<double>(), s["ms_median"].get<double>());
    }
  }
  md +=
      "\nRR counts every pair (a failed localisation is not registered); localised wrongly: "
      "placed with RMSE >= 0.2 m (over the source's object points, whatever moved); RRE and RTE "
      "are over the localised ones. Moved: for (i) the sub-scene moved by its stored transform, "
      "for (ii) and (iii) the rescan in its own frame. xi is the paper's alignment score, "
      "normalised by the map's objects (small for a large map whatever the scan); scan coverage "
      "= consistent assigned pairs / the source's kept objects. Intervals: 95 %, bootstrap by "
      "room.\n";
  return md;
}

}  // namespace sgalign

#include "sgalign/eval/localization_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <unordered_set>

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

struct Job {
  const SceneGraph* subscene = nullptr;
  const SceneGraph* map = nullptr;
  bool moved = false;
};

StatusOr<LocalizationRecord> EvaluateOne(const AlignmentPipeline& pipeline, const Job& job,
                                         const BenchmarkSplit& split,
                                         const LocalizationEvalConfig& config) {
  LocalizationRecord rec;
  rec.subscene_id = job.subscene->scene_id;
  rec.room = RoomOf(split, rec.subscene_id);
  rec.moved = job.moved;
  rec.map_objects = static_cast<int>(job.map->objects.size());
  Eigen::Matrix4f gt = Eigen::Matrix4f::Identity();
  SceneGraph moved_scene;
  const SceneGraph* scan = job.subscene;
  if (job.moved) {
    const auto it = split.moved_transforms.find(rec.subscene_id);
    if (it == split.moved_transforms.end()) {
      return NotFound("no moved transform for sub-scene {}", rec.subscene_id);
    }
    moved_scene = TransformedSceneGraph(*job.subscene, it->second);
    scan = &moved_scene;
    // The inverse of the rigid M: [R^T, -R^T t].
    const Eigen::Matrix3f r = it->second.topLeftCorner<3, 3>();
    gt.topLeftCorner<3, 3>() = r.transpose();
    gt.topRightCorner<3, 1>() = -r.transpose() * it->second.topRightCorner<3, 1>();
  }
  LocalizeOptions options = config.options;
  options.top_k = std::max(1, rec.map_objects);
  auto localized = Localize(pipeline, *scan, *job.map, options);
  if (!localized.ok()) {
    if (localized.status().code() != StatusCode::kFailedPrecondition) {
      return localized.status().WithContext(rec.subscene_id);
    }
    rec.rejected = true;
    return rec;
  }
  const LocalizationResult& r = *localized;
  std::unordered_set<std::int32_t> map_ids;
  for (const SceneObject& o : job.map->objects) map_ids.insert(o.id);
  std::unordered_map<std::int32_t, const NodeMatch*> plain;
  for (const NodeMatch& m : r.alignment.trace.similarity_matches) plain[m.src_id] = &m;
  for (const NodeMatch& m : r.alignment.matches) {
    if (!map_ids.contains(m.src_id)) continue;  // not an anchor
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
  if (config.max_subscenes < 0 || config.threads < 1) {
    return InvalidArgument("localization eval: max_subscenes {} must be >= 0 and threads {} >= 1",
                           config.max_subscenes, config.threads);
  }
  BenchmarkLoadOptions load;
  load.keep_scan_cloud = false;  // objects' points only: the map has no use for the whole cloud
  SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit split, LoadBenchmarkSplit(dataset_root, config.split,
                                                                    GraphSet::kGroundTruth, load));
  SGALIGN_ASSIGN_OR_RETURN(std::vector<SceneGraph> scans,
                           LoadBenchmarkScans(dataset_root, config.split, load));
  std::unordered_map<std::string, const SceneGraph*> scan_by_id;
  for (const SceneGraph& s : scans) scan_by_id[s.scene_id] = &s;

  std::size_t count = split.subscenes.size();
  if (config.max_subscenes > 0) count = std::min<std::size_t>(count, config.max_subscenes);
  std::vector<Job> jobs;
  for (const bool moved : {false, true}) {
    if ((moved && !config.moved) || (!moved && !config.same_frame)) continue;
    for (std::size_t i = 0; i < count; ++i) {
      const SceneGraph& sub = split.subscenes[i];
      const auto it = scan_by_id.find(ScanOf(sub.scene_id));
      if (it == scan_by_id.end()) {
        return NotFound("sub-scene {}: its scan {} is not in the {} split's scans", sub.scene_id,
                        ScanOf(sub.scene_id), config.split);
      }
      jobs.push_back({&sub, it->second, moved});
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
      auto rec = EvaluateOne(pipeline, jobs[k], split, config);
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

nlohmann::json LocalizationJson(const LocalizationEvalResult& result) {
  nlohmann::json j;
  j["split"] = result.config.split;
  std::vector<const LocalizationRecord*> same, moved;
  for (const LocalizationRecord& r : result.records) (r.moved ? moved : same).push_back(&r);
  j["subscenes"] = std::max(same.size(), moved.size());
  j["max_subscenes"] = result.config.max_subscenes;
  const MapRefinementConfig& mr = result.config.options.refinement;
  j["refinement"] = {{"enabled", mr.enabled},
                     {"schedule", mr.schedule},
                     {"inlier_distance", mr.inlier_distance},
                     {"min_gain", mr.min_gain},
                     {"min_fitness", mr.min_fitness},
                     {"run_below_fitness", mr.run_below_fitness}};
  const MapRefinementConfig& refinement = result.config.options.refinement;
  if (!same.empty()) {
    j["same_frame"] = SettingJson(same);
    j["same_frame"]["refinement_grid"] = RefinementGrid(same, refinement);
  }
  if (!moved.empty()) {
    j["moved"] = SettingJson(moved);
    j["moved"]["refinement_grid"] = RefinementGrid(moved, refinement);
  }
  j["paper"] = {{"setting", "Table 7 (i): local scene on its prior map, no changes (real 3RScan)"},
                {"mrr", kPaperLocalizationMrr},
                {"hits", kPaperLocalizationHits},
                {"pairs", kPaperLocalizationPairs}};
  nlohmann::json per = nlohmann::json::array();
  for (const LocalizationRecord& r : result.records) {
    per.push_back({{"subscene", r.subscene_id},
                   {"moved", r.moved},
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

std::string RenderLocalizationMarkdown(const nlohmann::json& report) {
  if (!report.contains("localization")) return {};
  const nlohmann::json& l = report["localization"];
  std::string md = fmt::format(
      "\n## Localisation in a prior map ({} split, {} sub-scenes, each against its whole scan)\n\n"
      "The paper's Table 7 (i): a local scene aligned to the scene graph of its entire scan "
      "(no changes). Node matching ranks every map object for each anchor (candidates: the map's "
      "objects); registration is the pose the localize job returns.\n\n",
      l["split"].get<std::string>(), l["subscenes"].get<int>());
  md += "| setting | pairs | MRR | Hits@1 | Hits@2 | Hits@3 | Hits@4 | Hits@5 |\n";
  md += "|---|---|---|---|---|---|---|---|\n";
  const nlohmann::json& p = l["paper"];
  md += fmt::format(
      "| paper, Table 7 (i) (real 3RScan) | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | "
      "{:.3f} | {:.3f} |\n",
      p["pairs"].get<int>(), p["mrr"].get<double>(), p["hits"][0].get<double>(),
      p["hits"][1].get<double>(), p["hits"][2].get<double>(), p["hits"][3].get<double>(),
      p["hits"][4].get<double>());
  for (const char* setting : {"same_frame", "moved"}) {
    if (!l.contains(setting)) continue;
    const nlohmann::json& s = l[setting];
    for (const bool plain : {false, true}) {
      const nlohmann::json& r = plain ? s["similarity"] : s;
      md += fmt::format(
          "| ours, {}, {} | {} | {:.3f}{} | {:.3f}{} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n",
          setting, plain ? "similarity ranking" : "verified ranking (the answer)",
          s["pairs"].get<int>(), r["mrr"].get<double>(),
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
  md +=
      "\n| setting | localised | localised wrongly | RR (RMSE < 0.2 m) | RRE mean / median (deg) | "
      "RTE mean / "
      "median (cm) | verified | scan coverage | xi | assignment P / R | map refined | ms mean / "
      "median |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const char* setting : {"same_frame", "moved"}) {
    if (!l.contains(setting)) continue;
    const nlohmann::json& s = l[setting];
    md += fmt::format(
        "| {} | {:.3f} | {:.3f} | {:.3f} [{:.3f}, {:.3f}] | {:.2f} / {:.2f} | {:.2f} / {:.2f} | "
        "{:.3f} | "
        "{:.3f} | {:.3f} | {:.3f} / {:.3f} | {:.3f} | {:.0f} / {:.0f} |\n",
        setting, s["localized"].get<double>(), s["localized_wrong"].get<double>(),
        s["rr"].get<double>(), s["rr_ci95"][0].get<double>(), s["rr_ci95"][1].get<double>(),
        s["rre_deg_mean"].get<double>(), s["rre_deg_median"].get<double>(),
        s["rte_cm_mean"].get<double>(), s["rte_cm_median"].get<double>(),
        s["verified"].get<double>(), s["scan_coverage"].get<double>(), s["xi"].get<double>(),
        s["assignment"]["precision"].get<double>(), s["assignment"]["recall"].get<double>(),
        s["map_refined"].get<double>(), s["ms_mean"].get<double>(), s["ms_median"].get<double>());
  }
  md +=
      "\nRR counts every sub-scene (a failed localisation is not registered); localised wrongly: "
      "placed with RMSE >= 0.2 m; RRE and RTE are "
      "over the localised ones. xi is the paper's alignment score, normalised by the map's "
      "objects (small for a large map whatever the scan); scan coverage = consistent assigned "
      "pairs / the scan's kept objects. Intervals: 95 %, bootstrap by room.\n";
  return md;
}

}  // namespace sgalign

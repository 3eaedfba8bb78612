#include "sgalign/eval/changes_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <unordered_map>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/eval/bootstrap.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {
namespace {

constexpr std::size_t kClasses = std::size(kChangeClasses);

std::size_t ClassIndex(ChangeClass c) { return static_cast<std::size_t>(c); }

// The truth of one rescan, by object id.
struct RescanTruth {
  std::unordered_map<std::int32_t, ChangeClass> reference;  // reference objects placed by it
  std::set<std::int32_t> added;                             // rescan objects
  std::set<std::int32_t> rescan_left_out;
  std::set<std::int32_t> reference_left_out;
  std::unordered_map<std::int32_t, Eigen::Matrix4f> motions;
};

RescanTruth MakeTruth(const SceneGraph& reference, const SceneGraph& rescan,
                      const RescanInfo& info) {
  RescanTruth t;
  std::set<std::int32_t> ref_ids;
  std::set<std::int32_t> res_ids;
  for (const SceneObject& o : reference.objects) ref_ids.insert(o.id);
  for (const SceneObject& o : rescan.objects) res_ids.insert(o.id);
  const std::set<std::int32_t> removed(info.removed.begin(), info.removed.end());
  const std::set<std::int32_t> moved(info.moved.begin(), info.moved.end());
  const std::set<std::int32_t> relabelled(info.relabelled.begin(), info.relabelled.end());
  const std::set<std::int32_t> added(info.added.begin(), info.added.end());
  for (std::int32_t id : ref_ids) {
    if (removed.count(id) && !res_ids.count(id)) {
      t.reference[id] = ChangeClass::kRemoved;
    } else if (!res_ids.count(id) || removed.count(id)) {
      t.reference_left_out.insert(id);
    } else if (moved.count(id)) {
      t.reference[id] = ChangeClass::kMoved;
      t.motions[id] = info.moved_transforms.count(id) ? info.moved_transforms.at(id)
                                                      : Eigen::Matrix4f::Identity();
    } else if (relabelled.count(id)) {
      t.reference[id] = ChangeClass::kRelabelled;
    } else {
      t.reference[id] = ChangeClass::kUnchanged;
    }
  }
  for (std::int32_t id : res_ids) {
    if (added.count(id) && !ref_ids.count(id)) {
      t.added.insert(id);
    } else if (!ref_ids.count(id) || added.count(id)) {
      t.rescan_left_out.insert(id);
    }
  }
  return t;
}

// Per-room sums of one class: precision, recall and F1 as ratios of sums.
struct ClassSums {
  GroupedSums precision, recall, f1;
  int truth = 0, predicted = 0, correct = 0;
};

struct RunSums {
  std::array<ClassSums, kClasses> classes;
  std::vector<double> rotation_error_deg;
  std::vector<double> translation_error_cm;
  nlohmann::json wrong = nlohmann::json::array();  // the wrong predictions, for reading
};

void Score(const std::string& room, const SceneGraph& reference, const RescanTruth& truth,
           const ChangeDetectionResult& result, RunSums* sums) {
  std::array<int, kClasses> n_truth{};
  std::array<int, kClasses> n_predicted{};
  std::array<int, kClasses> n_correct{};
  for (const auto& [id, c] : truth.reference) ++n_truth[ClassIndex(c)];
  n_truth[ClassIndex(ChangeClass::kAdded)] += static_cast<int>(truth.added.size());
  std::unordered_map<std::int32_t, const SceneObject*> ref_objects;
  for (const SceneObject& o : reference.objects) ref_objects[o.id] = &o;
  for (const ObjectChange& c : result.objects) {
    if (c.reference_id && truth.reference_left_out.count(*c.reference_id)) continue;
    if (c.rescan_id && truth.rescan_left_out.count(*c.rescan_id)) continue;
    const std::size_t k = ClassIndex(c.change);
    ++n_predicted[k];
    bool right = false;
    if (c.change == ChangeClass::kAdded) {
      right = truth.added.count(*c.rescan_id) > 0;
    } else if (c.change == ChangeClass::kRemoved) {
      const auto it = truth.reference.find(*c.reference_id);
      right = it != truth.reference.end() && it->second == ChangeClass::kRemoved;
    } else {
      const auto it = truth.reference.find(*c.reference_id);
      right =
          *c.reference_id == *c.rescan_id && it != truth.reference.end() && it->second == c.change;
    }
    if (!right) {
      std::string truth_class = "none";
      if (c.reference_id && truth.reference.count(*c.reference_id)) {
        truth_class = ChangeClassName(truth.reference.at(*c.reference_id));
      } else if (c.rescan_id && truth.added.count(*c.rescan_id)) {
        truth_class = "added";
      }
      sums->wrong.push_back({{"room", room},
                             {"predicted", ChangeClassName(c.change)},
                             {"reference_id", c.reference_id.value_or(-1)},
                             {"rescan_id", c.rescan_id.value_or(-1)},
                             {"reference_label", c.reference_label},
                             {"rescan_label", c.rescan_label},
                             {"truth_of_reference_object", truth_class},
                             {"agreement", c.agreement},
                             {"motion_translation", c.motion_translation},
                             {"motion_rotation_deg", c.motion_rotation_deg}});
      continue;
    }
    ++n_correct[k];
    if (c.change == ChangeClass::kMoved) {
      const Eigen::Matrix4f& gt = truth.motions.at(*c.reference_id);
      sums->rotation_error_deg.push_back(RelativeRotationErrorDeg(c.motion, gt));
      const SceneObject* o = ref_objects.at(*c.reference_id);
      const Eigen::Vector3f centre =
          o->points.empty() ? Eigen::Vector3f::Zero() : Centroid(o->points.xyz);
      sums->translation_error_cm.push_back(
          100.0 * (TransformPoint(c.motion, centre) - TransformPoint(gt, centre)).norm());
    }
  }
  for (std::size_t k = 0; k < kClasses; ++k) {
    ClassSums& s = sums->classes[k];
    s.truth += n_truth[k];
    s.predicted += n_predicted[k];
    s.correct += n_correct[k];
    s.precision.Add(room, n_correct[k], n_predicted[k]);
    s.recall.Add(room, n_correct[k], n_truth[k]);
    s.f1.Add(room, 2.0 * n_correct[k], n_predicted[k] + n_truth[k]);
  }
}

ChangesRunScores Finish(const ChangeDetectionConfig& config, const RunSums& sums) {
  ChangesRunScores out;
  out.config = config;
  for (std::size_t k = 0; k < kClasses; ++k) {
    const ClassSums& s = sums.classes[k];
    ChangeClassScore c;
    c.truth = s.truth;
    c.predicted = s.predicted;
    c.correct = s.correct;
    c.precision = s.predicted > 0 ? static_cast<double>(s.correct) / s.predicted : 0.0;
    c.recall = s.truth > 0 ? static_cast<double>(s.correct) / s.truth : 0.0;
    c.f1 = s.predicted + s.truth > 0 ? 2.0 * s.correct / (s.predicted + s.truth) : 0.0;
    c.precision_ci = s.precision.Bootstrap95();
    c.recall_ci = s.recall.Bootstrap95();
    c.f1_ci = s.f1.Bootstrap95();
    out.classes.push_back(c);
  }
  out.moved_rotation_error_deg = sums.rotation_error_deg;
  out.moved_translation_error_cm = sums.translation_error_cm;
  out.wrong = sums.wrong;
  return out;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

nlohmann::json ConfigJson(const ChangeDetectionConfig& c) {
  return {{"agreement_tau", c.agreement_tau},
          {"in_place_min_agreement", c.in_place_min_agreement},
          {"moved_min_gain", c.moved_min_gain},
          {"min_motion_translation", c.min_motion_translation},
          {"min_motion_rotation_deg", c.min_motion_rotation_deg},
          {"moved_min_agreement", c.moved_min_agreement},
          {"moved_min_similarity", c.moved_min_similarity},
          {"max_motion", c.max_motion},
          {"max_size_ratio", c.max_size_ratio},
          {"yaw_starts", c.yaw_starts},
          {"voxel_size", c.voxel_size},
          {"refine_rounds", c.refine_rounds}};
}

nlohmann::json ScoresJson(const ChangesRunScores& s) {
  nlohmann::json j;
  j["config"] = ConfigJson(s.config);
  j["wrong"] = s.wrong;
  for (std::size_t k = 0; k < kClasses; ++k) {
    const ChangeClassScore& c = s.classes[k];
    j["classes"][std::string(ChangeClassName(kChangeClasses[k]))] = {
        {"truth", c.truth},
        {"predicted", c.predicted},
        {"correct", c.correct},
        {"precision", c.precision},
        {"recall", c.recall},
        {"f1", c.f1},
        {"precision_ci", c.precision_ci},
        {"recall_ci", c.recall_ci},
        {"f1_ci", c.f1_ci}};
  }
  const auto& rot = s.moved_rotation_error_deg;
  const auto& tr = s.moved_translation_error_cm;
  j["moved_pose"] = {{"objects", rot.size()},
                     {"rotation_error_deg_median", Quantile(rot, 0.5)},
                     {"rotation_error_deg_p90", Quantile(rot, 0.9)},
                     {"translation_error_cm_median", Quantile(tr, 0.5)},
                     {"translation_error_cm_p90", Quantile(tr, 0.9)}};
  return j;
}

}  // namespace

std::vector<ChangeDetectionConfig> ChangesThresholdGrid(const ChangeDetectionConfig& base) {
  std::vector<ChangeDetectionConfig> grid;
  const auto vary = [&](float ChangeDetectionConfig::*field, std::initializer_list<float> values) {
    for (float v : values) {
      if (v == base.*field) continue;
      ChangeDetectionConfig c = base;
      c.*field = v;
      grid.push_back(c);
    }
  };
  vary(&ChangeDetectionConfig::in_place_min_agreement, {0.3F, 0.4F, 0.5F, 0.6F, 0.7F});
  vary(&ChangeDetectionConfig::moved_min_gain, {0.F, 0.05F, 0.1F, 0.2F});
  vary(&ChangeDetectionConfig::min_motion_translation, {0.02F, 0.03F, 0.05F, 0.08F});
  vary(&ChangeDetectionConfig::min_motion_rotation_deg, {5.F, 10.F, 20.F});
  vary(&ChangeDetectionConfig::moved_min_agreement, {0.3F, 0.4F, 0.5F, 0.6F, 0.7F});
  vary(&ChangeDetectionConfig::moved_min_similarity, {0.3F, 0.5F, 0.7F, 1.F});
  vary(&ChangeDetectionConfig::agreement_tau, {0.03F, 0.05F, 0.08F});
  for (int rounds : {0, 1, 2, 3}) {
    if (rounds == base.refine_rounds) continue;
    ChangeDetectionConfig c = base;
    c.refine_rounds = rounds;
    grid.push_back(c);
  }
  return grid;
}

StatusOr<ChangesEvalResult> EvaluateChanges(const std::filesystem::path& dataset_root,
                                            const AlignmentPipeline& pipeline,
                                            const ChangesEvalConfig& config) {
  SGALIGN_RETURN_IF_ERROR(ValidateChangeDetectionConfig(config.options.config));
  for (const ChangeDetectionConfig& c : config.grid) {
    SGALIGN_RETURN_IF_ERROR(ValidateChangeDetectionConfig(c));
  }
  BenchmarkLoadOptions load;
  load.keep_scan_cloud = false;
  SGALIGN_ASSIGN_OR_RETURN(std::vector<SceneGraph> scans,
                           LoadBenchmarkScans(dataset_root, config.split, load));
  SGALIGN_ASSIGN_OR_RETURN(const std::vector<ScanIndexEntry> index, LoadScanIndex(dataset_root));
  std::unordered_map<std::string, const SceneGraph*> by_id;
  for (const SceneGraph& g : scans) by_id[g.scene_id] = &g;
  struct Task {
    const SceneGraph* reference = nullptr;
    const SceneGraph* rescan = nullptr;
    const RescanInfo* info = nullptr;
  };
  std::vector<Task> tasks;
  for (const ScanIndexEntry& e : index) {
    if (e.split != config.split) continue;
    for (const RescanInfo& r : e.rescans) {
      const auto ref = by_id.find(e.reference_id);
      const auto res = by_id.find(r.scan_id);
      if (ref == by_id.end() || res == by_id.end()) {
        return InvalidArgument("{}: rescan {} of {} is not among the {} split's scans",
                               dataset_root.string(), r.scan_id, e.reference_id, config.split);
      }
      tasks.push_back({ref->second, res->second, &r});
    }
  }
  if (config.max_rescans > 0 && static_cast<int>(tasks.size()) > config.max_rescans) {
    tasks.resize(static_cast<std::size_t>(config.max_rescans));
  }
  if (tasks.empty())
    return NotFound("{}: the {} split has no rescans", dataset_root.string(), config.split);

  std::vector<ChangeDetectionConfig> configs = {config.options.config};
  configs.insert(configs.end(), config.grid.begin(), config.grid.end());
  // Per task: its record and its result under every config.
  std::vector<RescanRecord> records(tasks.size());
  std::vector<std::vector<ChangeDetectionResult>> results(tasks.size());
  std::vector<Status> errors(tasks.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  const auto worker = [&]() {
    for (std::size_t t = next++; t < tasks.size(); t = next++) {
      const Task& task = tasks[t];
      RescanRecord& rec = records[t];
      rec.rescan_id = task.rescan->scene_id;
      rec.reference_id = task.reference->scene_id;
      StatusOr<RescanAlignment> alignment =
          AlignRescan(pipeline, *task.reference, *task.rescan, config.options.registration);
      if (!alignment.ok()) {
        errors[t] = alignment.status().WithContext(fmt::format("rescan {}", rec.rescan_id));
        continue;
      }
      rec.registered = alignment->registration.success;
      rec.register_ms = alignment->elapsed_ms;
      rec.rre_deg =
          RelativeRotationErrorDeg(alignment->registration.transform, task.info->to_reference);
      rec.rte_cm =
          RelativeTranslationErrorCm(alignment->registration.transform, task.info->to_reference);
      for (std::size_t c = 0; c < configs.size(); ++c) {
        StatusOr<ChangeDetectionResult> r =
            ClassifyAlignedRescan(*task.reference, *task.rescan, *alignment, configs[c]);
        if (!r.ok()) {
          errors[t] = r.status().WithContext(fmt::format("rescan {}", rec.rescan_id));
          break;
        }
        if (c == 0) {
          rec.classify_ms = r->classify_ms;
          if (r->registered) {
            rec.refined_rre_deg = RelativeRotationErrorDeg(r->transform, task.info->to_reference);
            rec.refined_rte_cm = RelativeTranslationErrorCm(r->transform, task.info->to_reference);
          }
        }
        results[t].push_back(std::move(*r));
      }
      const int d = ++done;
      if (config.progress) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        config.progress(d, static_cast<int>(tasks.size()));
      }
    }
  };
  std::vector<std::thread> threads;
  const int n_threads = std::clamp(config.threads, 1, static_cast<int>(tasks.size()));
  for (int i = 0; i < n_threads; ++i) threads.emplace_back(worker);
  for (std::thread& th : threads) th.join();
  for (const Status& e : errors) SGALIGN_RETURN_IF_ERROR(e);

  ChangesEvalResult out;
  out.config = config;
  std::vector<RunSums> sums(configs.size());
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    const RescanTruth truth = MakeTruth(*tasks[t].reference, *tasks[t].rescan, *tasks[t].info);
    records[t].objects_left_out =
        static_cast<int>(truth.reference_left_out.size() + truth.rescan_left_out.size());
    for (std::size_t c = 0; c < configs.size(); ++c) {
      Score(records[t].reference_id, *tasks[t].reference, truth, results[t][c], &sums[c]);
    }
  }
  out.rescans = std::move(records);
  out.scores = Finish(configs[0], sums[0]);
  for (std::size_t c = 1; c < configs.size(); ++c) out.grid.push_back(Finish(configs[c], sums[c]));
  return out;
}

nlohmann::json ChangesJson(const ChangesEvalResult& result) {
  nlohmann::json j = ScoresJson(result.scores);
  j["split"] = result.config.split;
  j["rescans"] = result.rescans.size();
  std::vector<double> rre;
  std::vector<double> rte;
  std::vector<double> refined_rre;
  std::vector<double> refined_rte;
  std::vector<double> reg_ms;
  std::vector<double> cls_ms;
  int registered = 0;
  int within = 0;
  int left_out = 0;
  nlohmann::json per = nlohmann::json::array();
  for (const RescanRecord& r : result.rescans) {
    left_out += r.objects_left_out;
    reg_ms.push_back(r.register_ms);
    cls_ms.push_back(r.classify_ms);
    if (r.registered) {
      ++registered;
      rre.push_back(r.rre_deg);
      rte.push_back(r.rte_cm);
      refined_rre.push_back(r.refined_rre_deg);
      refined_rte.push_back(r.refined_rte_cm);
      if (r.rre_deg <= 2.0 && r.rte_cm <= 5.0) ++within;
    }
    per.push_back({{"rescan", r.rescan_id},
                   {"reference", r.reference_id},
                   {"registered", r.registered},
                   {"rre_deg", r.rre_deg},
                   {"rte_cm", r.rte_cm},
                   {"refined_rre_deg", r.refined_rre_deg},
                   {"refined_rte_cm", r.refined_rte_cm},
                   {"register_ms", r.register_ms},
                   {"classify_ms", r.classify_ms},
                   {"objects_left_out", r.objects_left_out}});
  }
  const double n = std::max<double>(1.0, static_cast<double>(result.rescans.size()));
  j["registration"] = {{"registered", registered / n},
                       {"within_2deg_5cm", within / n},
                       {"rre_deg_median", Quantile(rre, 0.5)},
                       {"rre_deg_max", Quantile(rre, 1.0)},
                       {"rte_cm_median", Quantile(rte, 0.5)},
                       {"rte_cm_max", Quantile(rte, 1.0)},
                       {"refined_rre_deg_median", Quantile(refined_rre, 0.5)},
                       {"refined_rre_deg_max", Quantile(refined_rre, 1.0)},
                       {"refined_rte_cm_median", Quantile(refined_rte, 0.5)},
                       {"refined_rte_cm_max", Quantile(refined_rte, 1.0)},
                       {"register_ms_median", Quantile(reg_ms, 0.5)},
                       {"classify_ms_median", Quantile(cls_ms, 0.5)}};
  j["objects_left_out"] = left_out;
  j["per_rescan"] = per;
  j["grid"] = nlohmann::json::array();
  for (const ChangesRunScores& g : result.grid) j["grid"].push_back(ScoresJson(g));
  return j;
}

namespace {

std::string Pct(const nlohmann::json& v) { return fmt::format("{:.3f}", v.get<double>()); }
std::string Ci(const nlohmann::json& v) {
  return fmt::format("[{:.3f}, {:.3f}]", v[0].get<double>(), v[1].get<double>());
}

}  // namespace

std::string RenderChangesMarkdown(const nlohmann::json& report) {
  if (!report.contains("changes")) return {};
  const nlohmann::json& c = report["changes"];
  std::string md = "## Change detection\n\n";
  md += fmt::format(
      "{} rescans of the {} split against their reference scans (whole scans, each in its own "
      "frame); {} objects the truth cannot place left out. Brackets: 95 % intervals by room.\n\n",
      c["rescans"].get<int>(), c["split"].get<std::string>(), c["objects_left_out"].get<int>());
  md += "| class | truth | predicted | correct | precision | recall | F1 |\n";
  md += "|---|---|---|---|---|---|---|\n";
  for (ChangeClass k : kChangeClasses) {
    const nlohmann::json& s = c["classes"][std::string(ChangeClassName(k))];
    md += fmt::format("| {} | {} | {} | {} | {} {} | {} {} | {} {} |\n", ChangeClassName(k),
                      s["truth"].get<int>(), s["predicted"].get<int>(), s["correct"].get<int>(),
                      Pct(s["precision"]), Ci(s["precision_ci"]), Pct(s["recall"]),
                      Ci(s["recall_ci"]), Pct(s["f1"]), Ci(s["f1_ci"]));
  }
  const nlohmann::json& m = c["moved_pose"];
  md += fmt::format(
      "\nMoved objects found ({}): rotation error median {:.2f} deg (90th percentile {:.2f}), "
      "centre error median {:.2f} cm (90th percentile {:.2f}).\n",
      m["objects"].get<int>(), m["rotation_error_deg_median"].get<double>(),
      m["rotation_error_deg_p90"].get<double>(), m["translation_error_cm_median"].get<double>(),
      m["translation_error_cm_p90"].get<double>());
  const nlohmann::json& r = c["registration"];
  md += fmt::format(
      "Rescan registration: {:.3f} registered, {:.3f} within 2 deg / 5 cm; RRE median {:.2f} deg "
      "(max {:.2f}), RTE median {:.2f} cm (max {:.2f}); median time {:.0f} ms registration + "
      "{:.0f} ms classification per rescan. After the refinement on the objects in place: RRE "
      "median {:.2f} deg (max {:.2f}), RTE median {:.2f} cm (max {:.2f}).\n",
      r["registered"].get<double>(), r["within_2deg_5cm"].get<double>(),
      r["rre_deg_median"].get<double>(), r["rre_deg_max"].get<double>(),
      r["rte_cm_median"].get<double>(), r["rte_cm_max"].get<double>(),
      r["register_ms_median"].get<double>(), r["classify_ms_median"].get<double>(),
      r["refined_rre_deg_median"].get<double>(), r["refined_rre_deg_max"].get<double>(),
      r["refined_rte_cm_median"].get<double>(), r["refined_rte_cm_max"].get<double>());
  if (!c["grid"].empty()) {
    md +=
        "\nThreshold grid (the same registrations, one threshold changed from the above), F1 "
        "per class:\n\n| changed | unchanged | moved | removed | added | relabelled |\n"
        "|---|---|---|---|---|---|\n";
    const nlohmann::json& base = c["config"];
    for (const nlohmann::json& g : c["grid"]) {
      std::string changed;
      for (const auto& [key, value] : g["config"].items()) {
        if (value != base[key]) {
          changed +=
              fmt::format("{}{} = {:g}", changed.empty() ? "" : ", ", key, value.get<double>());
        }
      }
      md += "| " + changed;
      for (ChangeClass k : kChangeClasses) {
        md += " | " + Pct(g["classes"][std::string(ChangeClassName(k))]["f1"]);
      }
      md += " |\n";
    }
  }
  return md + "\n";
}

}  // namespace sgalign

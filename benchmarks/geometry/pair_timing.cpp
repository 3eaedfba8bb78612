// Time per pair on a generated benchmark, SGAligner's node matches vs the full-cloud baseline,
// measured side by side in one run on the same pairs, every call cold (no descriptor or feature
// cache; one thread). Times are process CPU milliseconds (the process runs one thread), which a
// machine shared with other jobs disturbs far less than wall time; wall time is printed too.
//  - registration: "service Register" = AlignmentPipeline::Register as the service calls it
//    (Align with the pose search when --refine-model gives the frame-aware model, then the
//    final fit and its fallbacks), mean / median / 95th percentile ms and RR, and the pose
//    search's share; "SGAligner K" = AlignmentPipeline::Align (pre-processing, embedding, top-K
//    node matching) + RegisterFromObjectMatches on the top-K candidates; "ground-truth matches" =
//    RegisterFromObjectMatches on the true node matches alone; baseline = RegisterFullClouds.
//    Mean and median ms, the ratio baseline / ours, and RR (RMSE < 0.2 m) of each.
//  - overlap check on the same overlapping pairs plus as many non-overlapping ones: Align (xi)
//    vs CheckFullCloudOverlap, mean ms and ratio; and the overlap check's first pass alone
//    (Align with refine off: both scenes embedded, matched, verified) with its matching and
//    verification part; and the whole check on cached scenes (a pipeline with the service's
//    caches, the scenes carrying their content key as a worker's do: one call to fill the
//    caches, then 20 timed, thread CPU). --bf16: the BF16 object encoder.
// `--memory node|full` instead registers the largest pair (most sub-scene points) once and
// prints the peak resident set before and after (getrusage; run each method in its own process).
// `--service-only` times the service's Register and the overlap check's first pass alone (the
// other paths, and the ratios, are skipped): a quick look while changing the final fit.
// docs/geometry.md records the figures and the command.
//
// Usage: geometry_pair_timing DATASET (--model M.safetensors --vocab V.txt | --random-model)
//          [--split val] [--pairs N] [--setting same_frame|moved] [--k K] [--seed S]
//          [--estimator own|pcl] [--no-icp] [--keep-planar] [--verbose] [--memory node|full]
//          [--refine-model M.safetensors] [--bf16] [--service-only]
//          [--pose-search FIELD=VALUE[:FIELD=VALUE...]] (sgalign eval's spelling)
//          [--fit-samples SOURCE/REFERENCE] [--fit-fine-distance METRES] [--fit-iterations N]
//          (the final fit's RegisterOptions::fit_*: where they differ from the shipped)
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/registration.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/feature_cache.h"
#include "sgalign/pipeline/options.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/preprocess/attribute_vocabulary.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Process CPU time and wall time since construction, milliseconds.
class Stopwatch {
 public:
  Stopwatch() : wall_(Clock::now()), cpu_(CpuMs()) {}
  double cpu() const { return CpuMs() - cpu_; }
  double wall() const {
    return std::chrono::duration<double, std::milli>(Clock::now() - wall_).count();
  }

 private:
  static double CpuMs() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
  }
  Clock::time_point wall_;
  double cpu_;
};

struct Options {
  std::string dataset;
  std::string model;
  std::string vocab;
  bool random_model = false;
  std::string split = "val";
  int pairs = 20;
  bool moved = false;
  int k = 2;
  std::uint64_t seed = 1;
  RobustEstimator estimator = RobustEstimator::kRansac;
  bool icp = true;
  bool keep_planar = false;
  bool verbose = false;
  std::string memory;
  std::string refine_model;
  bool bf16 = false;
  bool service_only = false;
  std::string pose_search;  // FIELD=VALUE[:...] where the pose search differs from the shipped
  RegisterOptions fit;      // its fit_* fields: the final fit's (the shipped unless given)
};

long PeakRssKb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2.0;
}

// The nearest-rank percentile, q in 0..1.
double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// The cached check's times by the size of the pair (the larger scene's objects): the issue's
// target is stated for 30-object scenes, and the enumeration of 2-match samples grows with the
// square of the candidates.
void PrintCachedBySize(const std::vector<double>& ms, const std::vector<std::size_t>& objects) {
  constexpr std::array<std::size_t, 4> kUpper = {20, 30, 40, std::numeric_limits<std::size_t>::max()};
  std::printf("the whole check on cached scenes by the larger scene's objects (thread CPU ms):\n");
  std::size_t lower = 0;
  for (std::size_t upper : kUpper) {
    std::vector<double> bin;
    for (std::size_t i = 0; i < ms.size(); ++i) {
      if (objects[i] > lower && objects[i] <= upper) bin.push_back(ms[i]);
    }
    const std::string range = upper == kUpper.back() ? "> " + std::to_string(lower)
                                                     : std::to_string(lower + 1) + "-" + std::to_string(upper);
    std::printf("  %-8s objects: %2zu pairs, mean %.3f, median %.3f, max %.3f\n", range.c_str(),
                bin.size(), Mean(bin), Median(bin), bin.empty() ? 0.0 : *std::max_element(bin.begin(), bin.end()));
    lower = upper;
  }
  std::vector<double> upto30;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    if (objects[i] <= 30) upto30.push_back(ms[i]);
  }
  std::printf("  up to 30 objects: %zu pairs, mean %.3f, median %.3f, 95th percentile %.3f\n",
              upto30.size(), Mean(upto30), Median(upto30), Percentile(upto30, 0.95));
}

// A randomly initialised model and a vocabulary of the split's words, in a temporary folder.
Status WriteRandomModel(const Options& o, const BenchmarkSplit& split, const fs::path& dir,
                        PipelineConfig* pc) {
  SGALIGN_ASSIGN_OR_RETURN(
      AttributeVocabulary vocab,
      AttributeVocabulary::Build(split.subscenes, VocabularyMode::kKindQualified));
  fs::create_directories(dir);
  SGALIGN_RETURN_IF_ERROR(vocab.Save(dir / "attributes.txt"));
  model::RandomInitOptions init;
  init.seed = o.seed;
  init.vocab_size = vocab.size();
  init.vocabulary = "attributes.txt";
  SGALIGN_RETURN_IF_ERROR(model::WriteRandomInitModel(dir / "model.safetensors", init));
  pc->model_path = (dir / "model.safetensors").string();
  pc->vocabulary_path = (dir / "attributes.txt").string();
  return Status::Ok();
}

std::vector<ObjectMatch> TopK(const AlignResult& aligned, int k) {
  std::vector<ObjectMatch> matches;
  for (const NodeMatch& m : aligned.matches) {
    for (int c = 0; c < std::min<int>(k, static_cast<int>(m.candidates.size())); ++c) {
      matches.emplace_back(m.src_id, m.candidates[static_cast<std::size_t>(c)].ref_id);
    }
  }
  return matches;
}

// The source points in the pair's overlap, in the scan's frame (registration_metrics.h).
std::vector<Eigen::Vector3f> SharedPoints(const SceneGraph& src, const SceneGraph& ref) {
  return OverlapSourcePoints(src.scan_cloud->points.xyz, ref.scan_cloud->points.xyz);
}

struct Side {
  std::vector<double> ms;  // CPU
  std::vector<double> wall;
  int registered = 0;
};

Status Run(const Options& o) {
  SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit split, LoadBenchmarkSplit(o.dataset, o.split));
  PipelineConfig pc;
  pc.model_path = o.model;
  pc.vocabulary_path = o.vocab;
  pc.refinement_model_path = o.refine_model;
  SGALIGN_ASSIGN_OR_RETURN(pc.pose_search, ParsePoseSearchSpec(o.pose_search));
  if (o.bf16) pc.precision = model::kernels::Precision::kBf16;
  pc.feature_cache_entries = 0;
  const fs::path tmp =
      fs::temp_directory_path() / ("sgalign-pair-timing-" + std::to_string(::getpid()));
  if (o.random_model) SGALIGN_RETURN_IF_ERROR(WriteRandomModel(o, split, tmp, &pc));
  auto created = CreateAlignmentPipeline(pc);
  // The same pipeline with the service's caches (features and embeddings kept per scene): the
  // overlap check as a repeated call on uploaded scenes costs it.
  PipelineConfig warm_config = pc;
  warm_config.feature_cache_entries = PipelineConfig{}.feature_cache_entries;
  auto warm_created = CreateAlignmentPipeline(warm_config);
  if (o.random_model) fs::remove_all(tmp);
  if (!created.ok()) return created.status();
  if (!warm_created.ok()) return warm_created.status();
  const AlignmentPipeline& pipeline = **created;
  const AlignmentPipeline& warm = **warm_created;

  RegistrationConfig rc;
  rc.estimator = o.estimator;
  rc.refine_icp = o.icp;
  if (o.keep_planar) rc.planar_object_thickness = 0.F;
  AlignOptions ao;
  ao.top_k = o.k;

  const auto scene = [&](const std::string& id) {
    const SceneGraph& g = split.subscenes[split.index.at(id)];
    return o.moved ? TransformedSceneGraph(g, split.moved_transforms.at(id)) : g;
  };
  const auto pose = [&](const std::string& id) {
    return o.moved ? split.moved_transforms.at(id) : Eigen::Matrix4f::Identity();
  };

  if (!o.memory.empty()) {
    const SubscenePair* largest = nullptr;
    std::size_t most = 0;
    for (const SubscenePair& p : split.pairs) {
      const std::size_t n = split.subscenes[split.index.at(p.src_id)].scan_cloud->points.size() +
                            split.subscenes[split.index.at(p.ref_id)].scan_cloud->points.size();
      if (n > most) {
        most = n;
        largest = &p;
      }
    }
    if (largest == nullptr) return NotFound("{}: no overlapping pair", o.dataset);
    const SceneGraph src = scene(largest->src_id);
    const SceneGraph ref = scene(largest->ref_id);
    const long before = PeakRssKb();
    bool ok = false;
    if (o.memory == "node") {
      SGALIGN_ASSIGN_OR_RETURN(AlignResult aligned, pipeline.Align(src, ref, ao));
      SGALIGN_ASSIGN_OR_RETURN(RegistrationResult r,
                               RegisterFromObjectMatches(src, ref, TopK(aligned, o.k), rc));
      ok = r.success;
    } else {
      SGALIGN_ASSIGN_OR_RETURN(
          RegistrationResult r,
          RegisterFullClouds(src.scan_cloud->points, ref.scan_cloud->points, rc));
      ok = r.success;
    }
    const long after = PeakRssKb();
    std::printf(
        "memory %s, pair %s / %s (%zu points in all): peak RSS before %ld KiB, after %ld "
        "KiB, increase %ld KiB (success=%d)\n",
        o.memory.c_str(), largest->src_id.c_str(), largest->ref_id.c_str(), most, before, after,
        after - before, ok ? 1 : 0);
    return Status::Ok();
  }

  // A seeded sample of the overlapping pairs, and as many non-overlapping ones.
  const auto sample = [&](std::size_t size, std::uint64_t seed) {
    std::vector<std::size_t> idx(size);
    std::iota(idx.begin(), idx.end(), 0);
    std::mt19937_64 rng(seed);
    std::shuffle(idx.begin(), idx.end(), rng);
    idx.resize(std::min<std::size_t>(size, static_cast<std::size_t>(o.pairs)));
    return idx;
  };
  Side service, node, anchors, full;
  std::vector<double> search_ms, register_ms, rre_deg, rte_cm;
  std::vector<double> align_ms, ratios, xi_ms, check_ms, first_ms, first_match_ms, cached_ms;
  std::vector<std::size_t> cached_objects;  // per cached check: the larger scene's objects
  AlignOptions first_only = ao;
  first_only.refine = false;
  // The overlap check's first pass alone (both scenes embedded, matched, verified; no pose
  // search), and its matching + verification part (what a call on cached embeddings costs).
  const auto time_first_pass = [&](const SceneGraph& src, const SceneGraph& ref) -> Status {
    Stopwatch t;
    SGALIGN_ASSIGN_OR_RETURN(AlignResult first, pipeline.Align(src, ref, first_only));
    first_ms.push_back(t.cpu());
    first_match_ms.push_back(first.match_ms);
    // On cached features and embeddings: one call fills the caches, then kCachedRepeats calls
    // are timed together (one call is near the clock's resolution).
    constexpr int kCachedRepeats = 20;
    // The scenes as a worker holds them (service/worker/worker_loop.cpp): loaded once from the
    // store, their content fingerprint computed once.
    SceneGraph stored_src = src;
    SceneGraph stored_ref = ref;
    stored_src.content_key = ComputeSceneFingerprint(stored_src);
    stored_ref.content_key = ComputeSceneFingerprint(stored_ref);
    SGALIGN_ASSIGN_OR_RETURN(AlignResult filled, warm.Align(stored_src, stored_ref, first_only));
    // The calling thread's CPU time: the call runs on it alone, and a busy machine's waits stay
    // out of it.
    const auto thread_cpu_ms = [] {
      timespec now{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
      return static_cast<double>(now.tv_sec) * 1e3 + static_cast<double>(now.tv_nsec) / 1e6;
    };
    const double cached_start = thread_cpu_ms();
    for (int r = 0; r < kCachedRepeats; ++r) {
      SGALIGN_ASSIGN_OR_RETURN(AlignResult again, warm.Align(stored_src, stored_ref, first_only));
      if (again.overlapping != filled.overlapping) {
        return Internal("the cached overlap check disagrees with its first call");
      }
    }
    cached_ms.push_back((thread_cpu_ms() - cached_start) / kCachedRepeats);
    cached_objects.push_back(std::max(src.objects.size(), ref.objects.size()));
    return Status::Ok();
  };
  const std::vector<std::size_t> chosen = sample(split.pairs.size(), o.seed);
  int done = 0;
  for (std::size_t i : chosen) {
    const SubscenePair& p = split.pairs[i];
    const SceneGraph src = scene(p.src_id);
    const SceneGraph ref = scene(p.ref_id);
    const Eigen::Matrix4f gt = pose(p.ref_id) * InverseRigidTransform(pose(p.src_id));
    const std::vector<Eigen::Vector3f> shared =
        TransformPoints(pose(p.src_id), SharedPoints(split.subscenes[split.index.at(p.src_id)],
                                                     split.subscenes[split.index.at(p.ref_id)]));
    const auto registered = [&](const RegistrationResult& r) {
      return r.success && !shared.empty() &&
             GroundTruthRmse(shared, r.transform, gt) < kRegistrationRecallRmse;
    };
    // The service's Register (Align with the pose search, then the final fit), the paper's
    // top-K fit, the ground-truth matches and the baseline one after the other on the same pair.
    RegisterOptions ro = o.fit;
    ro.align = ao;
    Stopwatch t_service;
    SGALIGN_ASSIGN_OR_RETURN(AlignResult searched, pipeline.Align(src, ref, ao));
    const double searched_ms = t_service.cpu();
    SGALIGN_ASSIGN_OR_RETURN(RegistrationResult served, pipeline.Register(src, ref, ro));
    service.ms.push_back(t_service.cpu() - searched_ms);
    service.wall.push_back(served.elapsed_ms);
    service.registered += registered(served) ? 1 : 0;
    search_ms.push_back(searched.refine_ms);
    register_ms.push_back(served.elapsed_ms - searched_ms);
    if (registered(served)) {
      rre_deg.push_back(RelativeRotationErrorDeg(served.transform, gt));
      rte_cm.push_back(RelativeTranslationErrorCm(served.transform, gt));
    }
    if (o.service_only) {
      if (o.verbose) {
        std::printf(
            "pair %s / %s, overlap %.2f: %7.1f ms (pose search %6.1f ms), %s, seed %s%s%s\n",
            p.src_id.c_str(), p.ref_id.c_str(), p.overlap, service.ms.back(), searched.refine_ms,
            registered(served) ? "registered" : "NOT registered",
            std::string(RegistrationSeedName(served.seed)).c_str(), served.success ? "" : ": ",
            served.failure_reason.c_str());
      }
      SGALIGN_RETURN_IF_ERROR(time_first_pass(src, ref));
      std::fprintf(stderr, "\roverlapping pairs %d/%zu", ++done, chosen.size());
      continue;
    }
    Stopwatch t_ours;
    SGALIGN_ASSIGN_OR_RETURN(AlignResult aligned, pipeline.Align(src, ref, ao));
    const double a_ms = t_ours.cpu();
    SGALIGN_ASSIGN_OR_RETURN(RegistrationResult ours,
                             RegisterFromObjectMatches(src, ref, TopK(aligned, o.k), rc));
    const double ours_ms = t_ours.cpu();
    node.wall.push_back(t_ours.wall());
    std::vector<ObjectMatch> truth;
    for (std::int32_t id : p.anchor_ids) {
      if (src.FindObject(id) && ref.FindObject(id)) truth.emplace_back(id, id);
    }
    Stopwatch t_anchors;
    SGALIGN_ASSIGN_OR_RETURN(RegistrationResult gt_reg,
                             RegisterFromObjectMatches(src, ref, truth, rc));
    const double anchors_ms = t_anchors.cpu();
    anchors.wall.push_back(t_anchors.wall());
    Stopwatch t_full;
    SGALIGN_ASSIGN_OR_RETURN(
        FullCloudOverlap base,
        CheckFullCloudOverlap(src.scan_cloud->points, ref.scan_cloud->points, rc, {}));
    const double full_ms = t_full.cpu();
    full.wall.push_back(t_full.wall());
    align_ms.push_back(a_ms);
    node.ms.push_back(ours_ms);
    anchors.ms.push_back(anchors_ms);
    full.ms.push_back(full_ms);
    node.registered += registered(ours) ? 1 : 0;
    anchors.registered += registered(gt_reg) ? 1 : 0;
    full.registered += registered(base.registration) ? 1 : 0;
    ratios.push_back(full_ms / ours_ms);
    if (o.verbose) {
      const auto line = [&](const char* name, const RegistrationResult& r, double ms) {
        std::printf("  %-8s %8.1f ms  %s  rmse %7.3f  inliers %5d / %5d  %s\n", name, ms,
                    registered(r) ? "ok  " : "FAIL",
                    r.success && !shared.empty() ? GroundTruthRmse(shared, r.transform, gt) : -1.0,
                    r.inliers, r.correspondences, r.failure_reason.c_str());
      };
      std::printf("pair %s / %s, overlap %.2f, %zu anchors\n", p.src_id.c_str(), p.ref_id.c_str(),
                  p.overlap, truth.size());
      line("service", served, service.ms.back());
      line("paper", ours, ours_ms);
      line("anchors", gt_reg, anchors_ms);
      line("full", base.registration, full_ms);
    }
    xi_ms.push_back(a_ms);
    check_ms.push_back(full_ms);
    SGALIGN_RETURN_IF_ERROR(time_first_pass(src, ref));
    std::fprintf(stderr, "\roverlapping pairs %d/%zu", ++done, chosen.size());
  }
  std::fprintf(stderr, "\n");
  done = 0;
  const std::vector<std::size_t> negatives = sample(split.non_overlapping_pairs.size(), o.seed + 1);
  for (std::size_t i : negatives) {
    const SubscenePair& p = split.non_overlapping_pairs[i];
    const SceneGraph src = scene(p.src_id);
    const SceneGraph ref = scene(p.ref_id);
    if (o.service_only) {
      SGALIGN_RETURN_IF_ERROR(time_first_pass(src, ref));
      continue;
    }
    Stopwatch t_xi;
    SGALIGN_ASSIGN_OR_RETURN(AlignResult aligned, pipeline.Align(src, ref, ao));
    xi_ms.push_back(t_xi.cpu());
    SGALIGN_RETURN_IF_ERROR(time_first_pass(src, ref));
    Stopwatch t_check;
    SGALIGN_ASSIGN_OR_RETURN(
        FullCloudOverlap base,
        CheckFullCloudOverlap(src.scan_cloud->points, ref.scan_cloud->points, rc, {}));
    check_ms.push_back(t_check.cpu());
    std::fprintf(stderr, "\rnon-overlapping pairs %d/%zu", ++done, negatives.size());
  }
  std::fprintf(stderr, "\n");

  const int n = static_cast<int>(service.ms.size());
  std::printf(
      "dataset %s, split %s, setting %s, %d overlapping + %zu non-overlapping pairs, seed "
      "%llu, K=%d, estimator %s, ICP %s, planar objects %s, model %s\n",
      o.dataset.c_str(), o.split.c_str(), o.moved ? "moved" : "same_frame", n, negatives.size(),
      static_cast<unsigned long long>(o.seed), o.k,
      o.estimator == RobustEstimator::kRansac ? "own" : "pcl", o.icp ? "on" : "off",
      o.keep_planar ? "described" : "skipped", o.random_model ? "random-init" : o.model.c_str());
  std::printf("registration, CPU ms per pair (mean / median; mean wall ms), RR:\n");
  std::printf(
      "  service Register (align + search + fit) %8.1f / %8.1f  (%8.1f)   RR %d/%d   "
      "(95th pct %.1f; pose search %.1f, fit after Align %.1f)\n",
      Mean(service.ms), Median(service.ms), Mean(service.wall), service.registered, n,
      Percentile(service.ms, 0.95), Mean(search_ms), Mean(register_ms));
  std::printf("  service Register's registered pairs: median RRE %.2f deg, median RTE %.2f cm\n",
              Median(rre_deg), Median(rte_cm));
  if (o.service_only) {
    std::printf(
        "overlap check's first pass, CPU ms per pair: mean %.2f, median %.2f; its matching + "
        "verification alone (wall): mean %.3f, median %.3f; the whole check on cached features "
        "and embeddings (thread CPU): mean %.3f, median %.3f, 95th percentile %.3f\n",
        Mean(first_ms), Median(first_ms), Mean(first_match_ms), Median(first_match_ms),
        Mean(cached_ms), Median(cached_ms), Percentile(cached_ms, 0.95));
    PrintCachedBySize(cached_ms, cached_objects);
    return Status::Ok();
  }
  std::printf("  baseline / service Register: ratio of mean CPU %.2f, of median CPU %.2f\n",
              Mean(full.ms) / std::max(1e-9, Mean(service.ms)),
              Median(full.ms) / std::max(1e-9, Median(service.ms)));
  std::printf(
      "  SGAligner K=%d (align + register)  %8.1f / %8.1f  (%8.1f)   RR %d/%d   (align alone "
      "%.1f)\n",
      o.k, Mean(node.ms), Median(node.ms), Mean(node.wall), node.registered, n, Mean(align_ms));
  std::printf("  ground-truth node matches        %8.1f / %8.1f  (%8.1f)   RR %d/%d\n",
              Mean(anchors.ms), Median(anchors.ms), Mean(anchors.wall), anchors.registered, n);
  std::printf("  full-cloud baseline              %8.1f / %8.1f  (%8.1f)   RR %d/%d\n",
              Mean(full.ms), Median(full.ms), Mean(full.wall), full.registered, n);
  std::printf(
      "  baseline / SGAligner: ratio of mean CPU %.2f, median of per-pair ratios %.2f, "
      "ratio of mean wall %.2f\n",
      Mean(full.ms) / std::max(1e-9, Mean(node.ms)), Median(ratios),
      Mean(full.wall) / std::max(1e-9, Mean(node.wall)));
  std::printf(
      "overlap check, CPU ms per pair over %zu pairs: SGAligner (xi) %.1f, full cloud %.1f, "
      "ratio %.1f\n",
      xi_ms.size(), Mean(xi_ms), Mean(check_ms), Mean(check_ms) / std::max(1e-9, Mean(xi_ms)));
  std::printf(
      "overlap check's first pass (embedded, matched, verified; no pose search), CPU ms "
      "per pair: mean %.2f, median %.2f; its matching + verification alone (wall): mean "
      "%.3f, median %.3f; the whole check on cached features and embeddings (thread CPU): mean %.3f, "
      "median %.3f; object encoder %s\n",
      Mean(first_ms), Median(first_ms), Mean(first_match_ms), Median(first_match_ms),
      Mean(cached_ms), Median(cached_ms), o.bf16 ? "bf16" : "fp32");
  PrintCachedBySize(cached_ms, cached_objects);
  return Status::Ok();
}

}  // namespace
}  // namespace sgalign

int main(int argc, char** argv) {
  sgalign::Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--model")
      o.model = next();
    else if (a == "--vocab")
      o.vocab = next();
    else if (a == "--random-model")
      o.random_model = true;
    else if (a == "--split")
      o.split = next();
    else if (a == "--pairs")
      o.pairs = std::stoi(next());
    else if (a == "--setting")
      o.moved = next() == "moved";
    else if (a == "--k")
      o.k = std::stoi(next());
    else if (a == "--seed")
      o.seed = std::stoull(next());
    else if (a == "--estimator")
      o.estimator = next() == "pcl" ? sgalign::RobustEstimator::kPclRansac
                                    : sgalign::RobustEstimator::kRansac;
    else if (a == "--no-icp")
      o.icp = false;
    else if (a == "--keep-planar")
      o.keep_planar = true;
    else if (a == "--verbose")
      o.verbose = true;
    else if (a == "--memory")
      o.memory = next();
    else if (a == "--refine-model")
      o.refine_model = next();
    else if (a == "--bf16")
      o.bf16 = true;
    else if (a == "--service-only")
      o.service_only = true;
    else if (a == "--pose-search")
      o.pose_search = next();
    else if (a == "--fit-samples") {
      unsigned long src = 0;
      unsigned long ref = 0;
      const std::string spec = next();
      if (std::sscanf(spec.c_str(), "%lu/%lu", &src, &ref) != 2) {
        std::fprintf(stderr, "--fit-samples wants SOURCE/REFERENCE, e.g. 256/1024\n");
        return 2;
      }
      o.fit.fit_source_samples = src;
      o.fit.fit_reference_samples = ref;
    } else if (a == "--fit-iterations")
      o.fit.fit_icp.iterations = std::stoi(next());
    else if (a == "--fit-fine-distance")
      o.fit.fit_icp.distances.back() = std::stof(next());
    else if (!a.empty() && a[0] != '-' && o.dataset.empty())
      o.dataset = a;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (o.dataset.empty() || (!o.random_model && (o.model.empty() || o.vocab.empty())) ||
      (!o.memory.empty() && o.memory != "node" && o.memory != "full")) {
    std::fprintf(
        stderr,
        "usage: geometry_pair_timing DATASET (--model M --vocab V | --random-model) [options]\n");
    return 2;
  }
  const sgalign::Status s = sgalign::Run(o);
  if (!s.ok()) {
    std::fprintf(stderr, "geometry_pair_timing: %s\n", s.ToString().c_str());
    return 1;
  }
  return 0;
}

// The cost and the effect of geometric verification + one-to-one assignment (method.md section
// 6) in AlignmentPipeline::Align and Register, on a generated benchmark, both variants on the
// same pairs in one run:
//  - "plain": AlignOptions{verify = false, assignment = kTopK} (the paper's independent top-K);
//  - "verified": the defaults (verification on, Hungarian assignment with a dustbin).
// Align: every pair is aligned once untimed per variant (the pipeline's feature cache then
// holds both scenes, so what is timed is embedding + matching, the part verification adds to),
// then `--repeats` times per variant, interleaved. Times are process CPU ms per call (one
// thread); the overhead is the ratio of the mean verified to the mean plain time.
// `--register`: also RegisterOptions through the pipeline's Register with each variant (top_k
// = --k for plain), and RR (ground-truth RMSE < 0.2 m), RRE and RTE (means over successful
// estimates), the transform's origin for verified (point fit / ICP from the coarse transform).
// `--overlap`: instead of the timing summary, the verified overlap decision (AlignResult::
// overlapping) against xi on every overlapping and non-overlapping pair of the split, for a grid
// of min_consistent / min_coverage values.
// `--tilt-deg D1,D2,...`: instead, robustness to small tilts (gravity axes that disagree): each
// pair's source sub-scene is tilted by D degrees about a random horizontal axis through its
// centroid (seeded), on top of the setting's frames; node matching Hits@1 and MRR over the
// reference candidates of the source objects whose id is in both sub-scenes (more than the
// benchmark's anchors; plain ranking with --modalities, default all), the
// verified assignment's precision and recall, and with --register RR of Register with the 4-DoF
// (default) and the 6-DoF verification. D = 0 is the untilted baseline.
// docs/geometry.md records the figures and the command.
//
// Usage: align_verification_timing DATASET --model M.safetensors --vocab V.txt [--split val]
//          [--pairs N] [--setting same_frame|moved] [--repeats R] [--seed S] [--register] [--k K]
//          [--overlap] [--min-similarity F] [--verbose] [--pair SRC_ID/REF_ID]
//          [--tilt-deg D1,D2,...] [--modalities P,S,R,A] [--refine-model W.safetensors]
//          [--pose-variant FIELD=VALUE[:FIELD=VALUE...]]...
// `--refine-model`: the pipeline pairs the (invariant) model with this world-frame one, and a
// third variant, "refined" (AlignOptions::refine, the pose search of pose_search.h), is timed
// and registered beside the others; "verified" then has the search off. `--pose-variant`
// (repeatable, with --refine-model): one more pipeline whose pose search has the named
// PoseSearchConfig fields changed (e.g. `yaw_steps=12:hypotheses=1`, `max_tilt=0`), timed in the
// same loop, so a setting's cost is a ratio of one run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/pipeline/options.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign {
namespace {

double CpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2.0;
}

struct Options {
  std::string dataset, model, vocab, split = "val";
  int pairs = 40;
  bool moved = false;
  int repeats = 5;
  std::uint64_t seed = 1;
  bool register_pairs = false;
  bool overlap = false;
  bool verbose = false;
  int k = 1;
  std::string modalities = "P,S,R,A";  // --modalities, for the tilt study's ranking
  std::vector<float> tilts;  // --tilt-deg: the tilt study instead of the timing (see TiltStudy)
  std::string only;  // --pair SRC_ID/REF_ID: that pair alone (with --verbose, to look at one)
  std::optional<float>
      min_similarity;                 // the verified variant's dustbin floor (default: the model's)
  std::string refine_model;           // --refine-model: also time and register the refined variant
  std::vector<std::string> pose_variants;  // --pose-variant: FIELD=VALUE[:FIELD=VALUE...]
};

// The verified overlap decision against xi on overlapping and non-overlapping pairs, over a
// grid of thresholds (P / R / F1 of "overlapping").
struct OverlapSample {
  bool label = false;
  bool verified = false;
  int consistent = 0;  // consistent assigned pairs
  float coverage = 0.F;
  float xi = 0.F;
};

void PrintDecision(const char* name, const std::vector<OverlapSample>& s,
                   const std::function<bool(const OverlapSample&)>& decide) {
  int tp = 0, fp = 0, fn = 0;
  for (const OverlapSample& x : s) {
    const bool d = decide(x);
    tp += d && x.label;
    fp += d && !x.label;
    fn += !d && x.label;
  }
  const double p = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0.0;
  const double r = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 0.0;
  std::printf("  %-40s P %.3f  R %.3f  F1 %.3f\n", name, p, r,
              p + r > 0 ? 2 * p * r / (p + r) : 0.0);
}

// The source points in the pair's overlap, in the scan's frame (registration_metrics.h).
std::vector<Eigen::Vector3f> SharedPoints(const SceneGraph& src, const SceneGraph& ref) {
  return OverlapSourcePoints(src.scan_cloud->points.xyz, ref.scan_cloud->points.xyz);
}

struct RegistrationTally {
  int pairs = 0, estimated = 0, recalled = 0, pose_icp = 0, unverified_fit = 0, full_cloud = 0;
  std::vector<double> rre, rte, ms;
  void Print(const char* name) const {
    std::printf(
        "  %-34s RR %3d/%3d (%.1f %%)  estimated %3d  RRE %.3f deg  RTE %.2f cm (means over "
        "estimates)  CPU ms %.1f mean  unverified fit %d  ICP from the pose %d  full cloud %d\n",
        name, recalled, pairs, 100.0 * recalled / std::max(1, pairs), estimated, Mean(rre),
        Mean(rte), Mean(ms), unverified_fit, pose_icp, full_cloud);
  }
};

// The tilt study (--tilt-deg): per tilt, over the sampled pairs.
Status TiltStudy(const Options& o, const BenchmarkSplit& split, const AlignmentPipeline& pipeline,
                 const std::vector<std::size_t>& idx) {
  const auto pose = [&](const std::string& id) {
    return o.moved ? split.moved_transforms.at(id) : Eigen::Matrix4f::Identity();
  };
  std::printf(
      "tilt study: dataset %s, split %s, setting %s, %zu pairs, seed %llu, model %s, ranking "
      "modalities %s\n",
      o.dataset.c_str(), o.split.c_str(), o.moved ? "moved" : "same_frame", idx.size(),
      static_cast<unsigned long long>(o.seed), o.model.c_str(), o.modalities.c_str());
  for (const float tilt_deg : o.tilts) {
    std::mt19937_64 rng(o.seed + 1000);
    std::uniform_real_distribution<float> angle(0.F, 6.2831853F);
    int anchors = 0, hits1 = 0, assigned = 0, assigned_right = 0;
    double rr_sum = 0.0;
    RegistrationTally yaw, rigid;
    for (const std::size_t i : idx) {
      const SubscenePair& p = split.pairs[i];
      const SceneGraph& src0 = split.subscenes[split.index.at(p.src_id)];
      const SceneGraph& ref0 = split.subscenes[split.index.at(p.ref_id)];
      const float a = angle(rng);
      const Eigen::Vector3f axis(std::cos(a), std::sin(a), 0.F);
      Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
      std::size_t n = 0;
      for (const SceneObject& obj : src0.objects) {
        for (const Eigen::Vector3f& q : obj.points.xyz) centroid += q;
        n += obj.points.xyz.size();
      }
      if (n > 0) centroid /= static_cast<float>(n);
      Eigen::Matrix4f tilt = Eigen::Matrix4f::Identity();
      tilt.topLeftCorner<3, 3>() =
          Eigen::AngleAxisf(tilt_deg * 3.14159265F / 180.F, axis).toRotationMatrix();
      tilt.topRightCorner<3, 1>() = centroid - tilt.topLeftCorner<3, 3>() * centroid;
      const Eigen::Matrix4f src_pose = pose(p.src_id) * tilt;
      const SceneGraph src = TransformedSceneGraph(src0, src_pose);
      const SceneGraph ref = o.moved ? TransformedSceneGraph(ref0, pose(p.ref_id)) : ref0;
      AlignOptions plain;
      plain.verify = false;
      plain.assignment = AssignmentKind::kTopK;
      plain.top_k = static_cast<int>(ref.objects.size());
      plain.modalities = o.modalities;
      auto ranked = pipeline.Align(src, ref, plain);
      if (!ranked.ok()) {
        if (ranked.status().code() == StatusCode::kFailedPrecondition) continue;
        return ranked.status();
      }
      for (const NodeMatch& m : ranked->matches) {
        if (ref.FindObject(m.src_id) == nullptr) continue;
        ++anchors;
        for (std::size_t r = 0; r < m.candidates.size(); ++r) {
          if (m.candidates[r].ref_id != m.src_id) continue;
          hits1 += r == 0 ? 1 : 0;
          rr_sum += 1.0 / static_cast<double>(r + 1);
          break;
        }
      }
      AlignOptions verified;
      if (o.min_similarity) verified.min_similarity = *o.min_similarity;
      SGALIGN_ASSIGN_OR_RETURN(const AlignResult v, pipeline.Align(src, ref, verified));
      for (const AssignedMatch& m : v.assignment) {
        ++assigned;
        assigned_right += m.src_id == m.ref_id ? 1 : 0;
      }
      if (!o.register_pairs) continue;
      const Eigen::Matrix4f gt = pose(p.ref_id) * InverseRigidTransform(src_pose);
      const std::vector<Eigen::Vector3f> shared =
          TransformPoints(src_pose, SharedPoints(src0, ref0));
      for (const bool six : {false, true}) {
        RegisterOptions ro;
        ro.align = verified;
        if (six) ro.align.verification_model = VerificationModel::kRigid;
        const double t = CpuMs();
        SGALIGN_ASSIGN_OR_RETURN(RegistrationResult r, pipeline.Register(src, ref, ro));
        RegistrationTally& tally = six ? rigid : yaw;
        tally.ms.push_back(CpuMs() - t);
        ++tally.pairs;
        if (r.seed == RegistrationSeed::kPoseIcp) ++tally.pose_icp;
        if (r.seed == RegistrationSeed::kUnverifiedFit) ++tally.unverified_fit;
        if (r.seed == RegistrationSeed::kFullCloud) ++tally.full_cloud;
        if (!r.success) continue;
        ++tally.estimated;
        tally.rre.push_back(RelativeRotationErrorDeg(r.transform, gt));
        tally.rte.push_back(RelativeTranslationErrorCm(r.transform, gt));
        if (!shared.empty() && GroundTruthRmse(shared, r.transform, gt) < kRegistrationRecallRmse)
          ++tally.recalled;
      }
    }
    std::printf(
        "tilt %.1f deg: anchors %d  Hits@1 %.3f  MRR %.3f (plain ranking over reference "
        "candidates)  verified assignment P %.3f R %.3f\n",
        tilt_deg, anchors, anchors ? static_cast<double>(hits1) / anchors : 0.0,
        anchors ? rr_sum / anchors : 0.0,
        assigned ? static_cast<double>(assigned_right) / assigned : 0.0,
        anchors ? static_cast<double>(assigned_right) / anchors : 0.0);
    if (o.register_pairs) {
      yaw.Print("4-DoF");
      rigid.Print("6-DoF");
    }
    std::fflush(stdout);
  }
  return Status::Ok();
}

Status Run(const Options& o) {
  SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit split, LoadBenchmarkSplit(o.dataset, o.split));
  PipelineConfig pc;
  pc.model_path = o.model;
  pc.vocabulary_path = o.vocab;
  pc.refinement_model_path = o.refine_model;
  SGALIGN_ASSIGN_OR_RETURN(auto pipeline, CreateAlignmentPipeline(pc));
  const bool refine = !o.refine_model.empty();
  // Other refinement settings timed beside the default, each by its own pipeline.
  struct RefineVariant {
    const char* name;  // how the table names it
    const char* cost;  // what the default's ratio to it measures
    std::unique_ptr<AlignmentPipeline> pipeline;
    std::vector<double> ms, refine_only_ms;
  };
  std::vector<RefineVariant> variants;
  for (const std::string& spec : o.pose_variants) {
    if (!refine) return InvalidArgument("--pose-variant needs --refine-model");
    PipelineConfig g = pc;
    SGALIGN_ASSIGN_OR_RETURN(g.pose_search, ParsePoseSearchSpec(spec));
    SGALIGN_ASSIGN_OR_RETURN(auto p, CreateAlignmentPipeline(g));
    variants.push_back({spec.c_str(), "the default's cost / this variant's", std::move(p), {}, {}});
  }
  const auto scene = [&](const std::string& id) {
    const SceneGraph& g = split.subscenes[split.index.at(id)];
    return o.moved ? TransformedSceneGraph(g, split.moved_transforms.at(id)) : g;
  };
  const auto pose = [&](const std::string& id) {
    return o.moved ? split.moved_transforms.at(id) : Eigen::Matrix4f::Identity();
  };
  AlignOptions plain;
  plain.verify = false;
  plain.assignment = AssignmentKind::kTopK;
  plain.top_k = o.k;
  AlignOptions verified;
  if (o.min_similarity) verified.min_similarity = *o.min_similarity;
  verified.refine = false;
  AlignOptions refined = verified;  // the service's default with the shipped model pair
  refined.refine = true;

  std::vector<std::size_t> idx(split.pairs.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::mt19937_64 rng(o.seed);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(std::min<std::size_t>(idx.size(), static_cast<std::size_t>(o.pairs)));
  if (!o.only.empty()) {
    idx.clear();
    for (std::size_t i = 0; i < split.pairs.size(); ++i) {
      if (split.pairs[i].src_id + "/" + split.pairs[i].ref_id == o.only) idx.push_back(i);
    }
    if (idx.empty()) return NotFound("no pair {} in split {}", o.only, o.split);
  }
  if (!o.tilts.empty()) return TiltStudy(o, split, *pipeline, idx);

  std::vector<double> plain_ms, verified_ms, verify_only_ms, refined_ms, refine_only_ms;
  int verified_pairs = 0;
  int refined_pairs = 0;
  RegistrationTally reg_plain, reg_verified_only, reg_verified, reg_refined;
  int done = 0;
  for (std::size_t i : idx) {
    const SubscenePair& p = split.pairs[i];
    const SceneGraph src = scene(p.src_id);
    const SceneGraph ref = scene(p.ref_id);
    auto warm = pipeline->Align(src, ref, plain);
    if (!warm.ok()) {
      if (warm.status().code() == StatusCode::kFailedPrecondition) continue;  // rejected scene
      return warm.status();
    }
    SGALIGN_ASSIGN_OR_RETURN(const AlignResult first_verified, pipeline->Align(src, ref, verified));
    if (refine) SGALIGN_RETURN_IF_ERROR(pipeline->Align(src, ref, refined).status());
    for (RefineVariant& v : variants) {
      SGALIGN_RETURN_IF_ERROR(v.pipeline->Align(src, ref, refined).status());
    }
    if (o.verbose) {
      // Object ids name the same object in both sub-scenes of a scan.
      int shared = 0;
      for (const SceneObject& so : src.objects) shared += ref.FindObject(so.id) != nullptr ? 1 : 0;
      int top1 = 0;
      for (const NodeMatch& m : warm->matches)
        top1 += !m.candidates.empty() && m.candidates[0].ref_id == m.src_id ? 1 : 0;
      int consistent = 0, consistent_right = 0;
      for (const AssignedMatch& a : first_verified.assignment) {
        consistent += a.consistent ? 1 : 0;
        consistent_right += a.consistent && a.src_id == a.ref_id ? 1 : 0;
      }
      std::printf(
          "  %s / %s objects %zu / %zu, shared %d, plain top-1 right %d, verified %s, consistent "
          "assigned %d (right %d), coverage %.2f\n",
          p.src_id.c_str(), p.ref_id.c_str(), src.objects.size(), ref.objects.size(), shared, top1,
          first_verified.verified ? "yes" : "no", consistent, consistent_right,
          first_verified.coverage);
      if (!o.only.empty()) {
        for (const AssignedMatch& a : first_verified.assignment) {
          std::printf("    %3d %-16s -> %3d %-16s %.3f %s\n", a.src_id,
                      src.FindObject(a.src_id)->label.c_str(), a.ref_id,
                      ref.FindObject(a.ref_id)->label.c_str(), a.score,
                      a.consistent ? "consistent" : "");
        }
      }
    }
    std::vector<double> a, b, c;
    std::vector<std::vector<double>> per_variant(variants.size());
    for (int r = 0; r < o.repeats; ++r) {
      double t = CpuMs();
      SGALIGN_RETURN_IF_ERROR(pipeline->Align(src, ref, plain).status());
      a.push_back(CpuMs() - t);
      t = CpuMs();
      SGALIGN_ASSIGN_OR_RETURN(AlignResult v, pipeline->Align(src, ref, verified));
      b.push_back(CpuMs() - t);
      if (r == 0) {
        verify_only_ms.push_back(v.verify_ms);
        verified_pairs += v.verified ? 1 : 0;
      }
      if (!refine) continue;
      t = CpuMs();
      SGALIGN_ASSIGN_OR_RETURN(AlignResult f, pipeline->Align(src, ref, refined));
      c.push_back(CpuMs() - t);
      if (r == 0) {
        refine_only_ms.push_back(f.refine_ms);
        refined_pairs += f.refined ? 1 : 0;
      }
      for (std::size_t k = 0; k < variants.size(); ++k) {
        t = CpuMs();
        SGALIGN_ASSIGN_OR_RETURN(AlignResult vr, variants[k].pipeline->Align(src, ref, refined));
        per_variant[k].push_back(CpuMs() - t);
        if (r == 0) variants[k].refine_only_ms.push_back(vr.refine_ms);
      }
    }
    plain_ms.push_back(Mean(a));
    verified_ms.push_back(Mean(b));
    if (refine) refined_ms.push_back(Mean(c));
    for (std::size_t k = 0; k < variants.size(); ++k)
      variants[k].ms.push_back(Mean(per_variant[k]));

    if (o.register_pairs) {
      const Eigen::Matrix4f gt = pose(p.ref_id) * InverseRigidTransform(pose(p.src_id));
      const std::vector<Eigen::Vector3f> shared =
          TransformPoints(pose(p.src_id), SharedPoints(split.subscenes[split.index.at(p.src_id)],
                                                       split.subscenes[split.index.at(p.ref_id)]));
      // plain: the paper's path; then verified without and with the full-cloud fallback; then
      // refined (with --refine-model).
      for (const int path : {0, 1, 2, 3}) {
        if (path == 3 && !refine) continue;
        const bool with = path > 0;
        RegisterOptions ro;
        ro.align = path == 3 ? refined : (with ? verified : plain);
        ro.full_cloud_fallback = path >= 2;
        const double t = CpuMs();
        SGALIGN_ASSIGN_OR_RETURN(RegistrationResult r, pipeline->Register(src, ref, ro));
        RegistrationTally& tally =
            path == 0 ? reg_plain
                      : (path == 1 ? reg_verified_only : (path == 2 ? reg_verified : reg_refined));
        tally.ms.push_back(CpuMs() - t);
        ++tally.pairs;
        if (r.seed == RegistrationSeed::kPoseIcp) ++tally.pose_icp;
        if (r.seed == RegistrationSeed::kUnverifiedFit) ++tally.unverified_fit;
        if (r.seed == RegistrationSeed::kFullCloud) ++tally.full_cloud;
        const double rmse_any = shared.empty() ? -1.0 : GroundTruthRmse(shared, r.transform, gt);
        if (o.verbose) {
          std::printf(
              "  %s / %s %-8s %s rmse %.3f  fitness %.3f  coarse RRE %.2f deg RTE %.1f cm  seed %s "
              " "
              "pairs used %zu  %s\n",
              p.src_id.c_str(), p.ref_id.c_str(),
              path == 0 ? "plain" : (path == 1 ? "no-fb" : (path == 2 ? "verified" : "refined")),
              r.success ? "ok  " : "fail", rmse_any, r.fitness,
              r.verified ? RelativeRotationErrorDeg(r.coarse_transform, gt) : -1.0,
              r.verified ? RelativeTranslationErrorCm(r.coarse_transform, gt) : -1.0,
              std::string(RegistrationSeedName(r.seed)).c_str(), r.matches_used.size(),
              r.failure_reason.c_str());
        }
        if (!r.success) continue;
        ++tally.estimated;
        tally.rre.push_back(RelativeRotationErrorDeg(r.transform, gt));
        tally.rte.push_back(RelativeTranslationErrorCm(r.transform, gt));
        const double rmse = rmse_any;
        if (!shared.empty() && rmse < kRegistrationRecallRmse) ++tally.recalled;
      }
    }
    std::fprintf(stderr, "\rpairs %d/%zu", ++done, idx.size());
  }
  std::fprintf(stderr, "\n");
  if (o.overlap) {
    std::vector<OverlapSample> samples;
    const auto add = [&](const SubscenePair& p, bool label) -> Status {
      auto r = pipeline->Align(scene(p.src_id), scene(p.ref_id), verified);
      if (!r.ok())
        return r.status().code() == StatusCode::kFailedPrecondition ? Status::Ok() : r.status();
      const int consistent =
          static_cast<int>(std::count_if(r->assignment.begin(), r->assignment.end(),
                                         [](const AssignedMatch& a) { return a.consistent; }));
      samples.push_back({label, r->verified, consistent, r->coverage, r->alignment_score});
      return Status::Ok();
    };
    for (const SubscenePair& p : split.pairs) SGALIGN_RETURN_IF_ERROR(add(p, true));
    for (const SubscenePair& p : split.non_overlapping_pairs)
      SGALIGN_RETURN_IF_ERROR(add(p, false));
    std::printf("overlap decision on %zu pairs (%zu overlapping, %zu not), setting %s:\n",
                samples.size(), split.pairs.size(), split.non_overlapping_pairs.size(),
                o.moved ? "moved" : "same_frame");
    for (float t : {0.2F, 0.4F, 0.55F, 0.64F}) {
      PrintDecision(("xi > " + std::to_string(t)).c_str(), samples,
                    [t](const OverlapSample& x) { return x.xi > t; });
    }
    PrintDecision("verified", samples, [](const OverlapSample& x) { return x.verified; });
    for (int n : {3, 4, 5}) {
      for (float c : {0.1F, 0.2F, 0.3F, 0.4F, 0.5F, 0.6F}) {
        const std::string name =
            "verified, >= " + std::to_string(n) + " consistent, coverage > " + std::to_string(c);
        PrintDecision(name.c_str(), samples, [n, c](const OverlapSample& x) {
          return x.verified && x.consistent >= n && x.coverage > c;
        });
      }
    }
    return Status::Ok();
  }
  const double mp = Mean(plain_ms);
  const double mv = Mean(verified_ms);
  std::printf("dataset %s, split %s, setting %s, %zu pairs, %d repeats, seed %llu, model %s\n",
              o.dataset.c_str(), o.split.c_str(), o.moved ? "moved" : "same_frame", plain_ms.size(),
              o.repeats, static_cast<unsigned long long>(o.seed), o.model.c_str());
  std::printf("Align, CPU ms per pair (features cached: embedding + matching), mean / median:\n");
  std::printf("  plain (top-%d, no verification)      %8.2f / %8.2f\n", o.k, mp, Median(plain_ms));
  std::printf(
      "  verified + Hungarian (defaults)    %8.2f / %8.2f   (verification + assignment "
      "alone %.2f ms wall; verified %d/%zu pairs)\n",
      mv, Median(verified_ms), Mean(verify_only_ms), verified_pairs, plain_ms.size());
  std::printf("  overhead: verified / plain = %.3f (%+.1f %%)\n", mv / std::max(1e-9, mp),
              100.0 * (mv / std::max(1e-9, mp) - 1.0));
  if (refine) {
    const double mr = Mean(refined_ms);
    std::printf(
        "  refined (+ pose search)         %8.2f / %8.2f   (refinement alone %.2f ms wall, "
        "its features cached; refined %d/%zu pairs)\n",
        mr, Median(refined_ms), Mean(refine_only_ms), refined_pairs, plain_ms.size());
    std::printf("  overhead: refined / plain = %.3f (%+.1f %%), refined / verified = %.3f\n",
                mr / std::max(1e-9, mp), 100.0 * (mr / std::max(1e-9, mp) - 1.0),
                mr / std::max(1e-9, mv));
    for (const RefineVariant& v : variants) {
      const double variant_mean = Mean(v.ms);
      std::printf("  %s %8.2f / %8.2f   (refinement alone %.2f ms wall)\n", v.name, variant_mean,
                  Median(v.ms), Mean(v.refine_only_ms));
      std::printf("  %s = %.3f (%+.1f %%)\n", v.cost, mr / std::max(1e-9, variant_mean),
                  100.0 * (mr / std::max(1e-9, variant_mean) - 1.0));
    }
  }
  if (o.register_pairs) {
    std::printf("Register (node matches), RR = ground-truth RMSE < 0.2 m:\n");
    reg_plain.Print("plain");
    reg_verified_only.Print("verified, no full-cloud fallback");
    reg_verified.Print(refine ? "verified, not refined" : "verified (default)");
    if (refine) reg_refined.Print("refined (default with the model pair)");
  }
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
    else if (a == "--split")
      o.split = next();
    else if (a == "--pairs")
      o.pairs = std::stoi(next());
    else if (a == "--setting")
      o.moved = next() == "moved";
    else if (a == "--repeats")
      o.repeats = std::max(1, std::stoi(next()));
    else if (a == "--seed")
      o.seed = std::stoull(next());
    else if (a == "--register")
      o.register_pairs = true;
    else if (a == "--overlap")
      o.overlap = true;
    else if (a == "--verbose")
      o.verbose = true;
    else if (a == "--k")
      o.k = std::stoi(next());
    else if (a == "--tilt-deg") {
      std::string list = next();
      for (std::size_t b = 0; b <= list.size();) {
        const std::size_t e = std::min(list.find(',', b), list.size());
        o.tilts.push_back(std::stof(list.substr(b, e - b)));
        b = e + 1;
      }
    } else if (a == "--modalities") {
      o.modalities = next();
    } else if (a == "--pair")
      o.only = next();
    else if (a == "--min-similarity")
      o.min_similarity = std::stof(next());
    else if (a == "--refine-model")
      o.refine_model = next();
    else if (a == "--pose-variant")
      o.pose_variants.push_back(next());
    else if (!a.empty() && a[0] != '-' && o.dataset.empty())
      o.dataset = a;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (o.dataset.empty() || o.model.empty() || o.vocab.empty()) {
    std::fprintf(stderr,
                 "usage: align_verification_timing DATASET --model M --vocab V [options]\n");
    return 2;
  }
  const sgalign::Status s = sgalign::Run(o);
  if (!s.ok()) {
    std::fprintf(stderr, "align_verification_timing: %s\n", s.ToString().c_str());
    return 1;
  }
  return 0;
}

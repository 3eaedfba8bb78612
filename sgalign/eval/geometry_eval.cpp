#include "sgalign/eval/geometry_eval.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>
#include <random>
#include <set>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/eval/bootstrap.h"
#include "sgalign/geometry/mosaic.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/matching/node_matching.h"
#include "sgalign/pipeline/options.h"

namespace sgalign {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double Ratio(double num, double den) { return den > 0.0 ? num / den : 0.0; }

std::string_view SettingName(bool moved) { return moved ? "moved" : "same_frame"; }

// Runs work(i) for every i in [0, n) on `threads` threads (the caller's included); the first
// error stops the remaining work and is returned. `progress` after each item, serialised.
Status ParallelFor(int n, int threads, const std::function<Status(int)>& work,
                   const std::function<void(int done)>& progress) {
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  Status error;
  int done = 0;
  auto run = [&] {
    for (int i = next++; i < n && !failed; i = next++) {
      Status s = work(i);
      std::lock_guard<std::mutex> lock(mutex);
      if (!s.ok()) {
        if (!failed.exchange(true)) error = std::move(s);
        return;
      }
      ++done;
      if (progress) progress(done);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, n); ++t) pool.emplace_back(run);
  run();
  for (auto& t : pool) t.join();
  return error;
}

// A sub-scene id is "<scan id>_<index>" (sgalign generate; the reference implementation's
// sub-scan naming).
std::string ScanIdOf(const std::string& subscene_id) {
  const std::size_t cut = subscene_id.rfind('_');
  return cut == std::string::npos ? subscene_id : subscene_id.substr(0, cut);
}
int SubsceneIndexOf(const std::string& subscene_id) {
  const std::size_t cut = subscene_id.rfind('_');
  if (cut == std::string::npos) return 0;
  try {
    return std::stoi(subscene_id.substr(cut + 1));
  } catch (...) {
    return 0;
  }
}

const std::vector<Eigen::Vector3f>& CloudOf(const SceneGraph& g) {
  return g.scan_cloud->points.xyz;
}

// The split's scenes as one frame setting sees them, and the transforms between frames.
struct SettingView {
  bool moved = false;
  const BenchmarkSplit* split = nullptr;
  std::vector<SceneGraph> moved_scenes;  // filled in the moved setting only

  const SceneGraph& Scene(const std::string& id) const {
    const std::size_t i = split->index.at(id);
    return moved ? moved_scenes[i] : split->subscenes[i];
  }
  // Scan frame -> the sub-scene's frame in this setting.
  Eigen::Matrix4f Pose(const std::string& id) const {
    return moved ? split->moved_transforms.at(id) : Eigen::Matrix4f::Identity();
  }
  // Maps the source sub-scene's frame into the reference's.
  Eigen::Matrix4f GroundTruth(const std::string& src, const std::string& ref) const {
    return Pose(ref) * InverseRigidTransform(Pose(src));
  }
};

struct EvalContext {
  const GeometryEvalConfig& config;
  const AlignmentPipeline& pipeline;
  const BenchmarkSplit& split;
  std::unordered_map<std::string, const SceneGraph*> scan_of_subscene;  // whole scan, scan frame
};

// The source points (scan frame) in the pair's overlap (OverlapSourcePoints).
std::vector<Eigen::Vector3f> SharedSourcePoints(const SceneGraph& src, const SceneGraph& ref) {
  return OverlapSourcePoints(CloudOf(src), CloudOf(ref));
}

// Node matches of the pair, or nullopt when the pipeline rejects one of the scenes.
StatusOr<std::optional<AlignResult>> AlignPair(const EvalContext& ctx, const SceneGraph& src,
                                               const SceneGraph& ref, int top_k,
                                               bool verified = false) {
  AlignOptions options = verified ? ctx.config.verified_align : AlignOptions{};
  options.verify = verified;
  options.top_k = top_k;
  options.modalities = ctx.config.modalities;
  auto aligned = ctx.pipeline.Align(src, ref, options);
  if (aligned.ok()) return std::optional<AlignResult>(std::move(aligned).value());
  if (aligned.status().code() == StatusCode::kFailedPrecondition) {
    return std::optional<AlignResult>();
  }
  return aligned.status().WithContext(src.scene_id + " / " + ref.scene_id);
}

std::vector<ObjectMatch> TopKObjectMatches(const AlignResult& aligned, int k) {
  std::vector<ObjectMatch> matches;
  for (const NodeMatch& m : aligned.matches) {
    const int n = std::min<int>(k, static_cast<int>(m.candidates.size()));
    for (int c = 0; c < n; ++c) {
      matches.emplace_back(m.src_id, m.candidates[static_cast<std::size_t>(c)].ref_id);
    }
  }
  return matches;
}

// Descriptors of one sub-scene in one setting, with the measured time of each: computed once
// and charged to every registration that uses them (what a cold call would spend on them).
struct SceneDescriptors {
  LocalFeatures cloud;
  double cloud_ms = 0.0;
  ObjectFeatures objects;
  std::map<std::int32_t, double> object_ms;
};

// Every object is described (planar ones too: a registration may fall back on them); a
// registration is charged only for the descriptors it used.
SceneDescriptors DescribeScene(const SceneGraph& g, const RegistrationConfig& rc, bool objects) {
  SceneDescriptors d;
  Clock::time_point t0 = Clock::now();
  d.cloud = ComputeFpfhFeatures(CloudOf(g), rc.features);
  d.cloud_ms = MillisecondsSince(t0);
  if (!objects) return d;
  for (const SceneObject& o : g.objects) {
    t0 = Clock::now();
    d.objects.emplace(o.id, ComputeFpfhFeatures(o.points.xyz, rc.features));
    d.object_ms[o.id] = MillisecondsSince(t0);
  }
  return d;
}

StatusOr<RegistrationResult> RegisterNodeMatches(
    const EvalContext& ctx, const SceneGraph& src, const SceneGraph& ref,
    std::span<const ObjectMatch> matches, const SceneDescriptors& src_d,
    const SceneDescriptors& ref_d, std::vector<PointCorrespondence>* putative,
    const std::optional<Eigen::Matrix4f>& prior = std::nullopt) {
  ObjectRegistrationDetail detail;
  SGALIGN_ASSIGN_OR_RETURN(
      RegistrationResult r,
      RegisterFromObjectFeatures(src, ref, matches, src_d.objects, ref_d.objects,
                                 ctx.config.registration_config, prior, &detail));
  for (std::int32_t id : detail.described_source) r.elapsed_ms += src_d.object_ms.at(id);
  for (std::int32_t id : detail.described_reference) r.elapsed_ms += ref_d.object_ms.at(id);
  if (putative != nullptr) *putative = std::move(detail.putative);
  return r;
}

StatusOr<FullCloudOverlap> RegisterWholeClouds(const EvalContext& ctx, const SceneGraph& src,
                                               const SceneGraph& ref, const SceneDescriptors& src_d,
                                               const SceneDescriptors& ref_d,
                                               std::vector<PointCorrespondence>* putative) {
  FullCloudOverlapConfig overlap;
  overlap.value = OverlapValue::kInlierRatio;
  overlap.threshold = ctx.config.baseline_threshold;
  SGALIGN_ASSIGN_OR_RETURN(FullCloudOverlap full,
                           CheckFullCloudOverlapWithFeatures(
                               src.scan_cloud->points, ref.scan_cloud->points, src_d.cloud,
                               ref_d.cloud, ctx.config.registration_config, overlap, putative));
  full.registration.elapsed_ms += src_d.cloud_ms + ref_d.cloud_ms;
  return full;
}

// The pipeline's Register with verification, as the service runs it (its time includes the
// alignment and every descriptor it computed); nullopt when the pipeline rejects a scene.
StatusOr<std::optional<RegistrationResult>> RegisterThroughPipeline(const EvalContext& ctx,
                                                                    const SceneGraph& src,
                                                                    const SceneGraph& ref) {
  RegisterOptions options;
  options.align = ctx.config.verified_align;
  options.align.verify = true;
  options.align.modalities = ctx.config.modalities;
  options.inlier_threshold = ctx.config.registration_config.ransac.inlier_threshold;
  options.confidence = ctx.config.registration_config.ransac.confidence;
  options.refine_icp = ctx.config.registration_config.refine_icp;
  options.full_cloud_fallback = ctx.config.full_cloud_fallback;
  options.min_fitness = ctx.config.min_fitness;
  options.fit_icp = ctx.config.fit_icp;
  options.fit_source_samples = ctx.config.fit_source_samples;
  options.fit_reference_samples = ctx.config.fit_reference_samples;
  auto r = ctx.pipeline.Register(src, ref, options);
  if (r.ok()) return std::optional<RegistrationResult>(std::move(r).value());
  if (r.status().code() == StatusCode::kFailedPrecondition) {
    return std::optional<RegistrationResult>();
  }
  return r.status().WithContext(src.scene_id + " / " + ref.scene_id);
}

// Everything the metrics need of one pair in one setting.
struct PairGeometry {
  Eigen::Matrix4f gt;
  std::vector<Eigen::Vector3f> gt_source_points;  // source frame
  std::vector<Eigen::Vector3f> source_raw;        // whole scan, source frame
  std::vector<Eigen::Vector3f> reference_raw;     // whole scan, reference frame
};

RegistrationRecord MakeRecord(const SubscenePair& pair, bool moved, std::string method,
                              const RegistrationResult& r,
                              std::span<const PointCorrespondence> putative,
                              const PairGeometry& geo, const SceneGraph& src,
                              const SceneGraph& ref) {
  RegistrationRecord rec;
  rec.src_id = pair.src_id;
  rec.ref_id = pair.ref_id;
  rec.overlap = pair.overlap;
  rec.moved = moved;
  rec.method = std::move(method);
  rec.success = r.success;
  rec.failure_reason = r.failure_reason;
  rec.correspondences = r.correspondences;
  rec.inliers = r.inliers;
  rec.fitness = r.fitness;
  rec.registration_ms = r.elapsed_ms;
  PairRegistrationInput in;
  in.success = r.success;
  in.est = r.transform;
  in.gt = geo.gt;
  in.gt_source_points = geo.gt_source_points;
  in.correspondences = putative;
  in.source = CloudOf(src);
  in.reference = CloudOf(ref);
  in.source_raw = geo.source_raw;
  in.reference_raw = geo.reference_raw;
  rec.metrics = EvaluatePairRegistration(in);
  return rec;
}

// The registration results a mosaic may reuse: (src id, ref id, method) -> result.
using RegistrationCache =
    std::map<std::tuple<std::string, std::string, std::string>, RegistrationResult>;

struct PairOutcome {
  std::optional<OverlapRecord> overlap;
  std::vector<RegistrationRecord> registrations;
  std::vector<std::pair<std::string, RegistrationResult>> results;  // by method, for mosaics
  bool skipped = false;
};

StatusOr<PairOutcome> EvaluatePair(const EvalContext& ctx, const SettingView& view,
                                   const SubscenePair& pair, bool overlapping,
                                   const SceneDescriptors& src_d, const SceneDescriptors& ref_d) {
  const GeometryEvalConfig& cfg = ctx.config;
  const SceneGraph& src = view.Scene(pair.src_id);
  const SceneGraph& ref = view.Scene(pair.ref_id);
  PairOutcome out;

  const bool do_registration =
      overlapping && cfg.registration && RegistrationOverlapRange(pair.overlap) >= 0;
  const int max_k = do_registration && !cfg.top_k.empty()
                        ? std::max(1, *std::max_element(cfg.top_k.begin(), cfg.top_k.end()))
                        : 1;
  SGALIGN_ASSIGN_OR_RETURN(std::optional<AlignResult> aligned, AlignPair(ctx, src, ref, max_k));
  std::optional<AlignResult> verified;
  if (cfg.verified) {
    SGALIGN_ASSIGN_OR_RETURN(verified,
                             AlignPair(ctx, src, ref, cfg.verified_align.top_k, /*verified=*/true));
  }
  std::vector<PointCorrespondence> full_putative;
  FullCloudOverlap full;
  if (cfg.full_cloud_baseline) {
    SGALIGN_ASSIGN_OR_RETURN(full,
                             RegisterWholeClouds(ctx, src, ref, src_d, ref_d, &full_putative));
  }
  if (cfg.overlap_check) {
    OverlapRecord o;
    o.src_id = pair.src_id;
    o.ref_id = pair.ref_id;
    o.moved = view.moved;
    o.overlapping = overlapping;
    o.rejected = !aligned.has_value();
    if (aligned) {
      o.xi = aligned->alignment_score;
      o.embed_ms = aligned->embed_ms;
      o.match_ms = aligned->match_ms;
    }
    o.baseline_value = full.inlier_ratio;
    o.baseline_ms = full.registration.elapsed_ms;
    if (verified) {
      o.verified = verified->verified;
      o.consistent_sources = verified->consistent_sources;
      o.consistent_assigned = verified->consistent_assigned;  // the overlap decision's count
      o.coverage = verified->coverage;
      o.verified_overlapping = verified->overlapping;
      o.verified_ms = verified->embed_ms + verified->match_ms;
    }
    out.overlap = o;
  }
  if (!do_registration) {
    out.skipped = overlapping && cfg.registration;
    return out;
  }

  PairGeometry geo;
  geo.gt = view.GroundTruth(pair.src_id, pair.ref_id);
  const std::vector<Eigen::Vector3f> shared =
      SharedSourcePoints(view.split->subscenes[view.split->index.at(pair.src_id)],
                         view.split->subscenes[view.split->index.at(pair.ref_id)]);
  if (shared.empty()) {
    out.skipped = true;
    return out;
  }
  geo.gt_source_points = TransformPoints(view.Pose(pair.src_id), shared);
  const SceneGraph* scan = ctx.scan_of_subscene.at(pair.src_id);
  geo.source_raw = TransformPoints(view.Pose(pair.src_id), CloudOf(*scan));
  geo.reference_raw = TransformPoints(view.Pose(pair.ref_id), CloudOf(*scan));

  std::vector<PointCorrespondence> putative;
  for (int k : cfg.top_k) {
    const std::string method = "k" + std::to_string(k);
    RegistrationResult r;
    putative.clear();
    if (aligned) {
      const std::vector<ObjectMatch> matches = TopKObjectMatches(*aligned, k);
      SGALIGN_ASSIGN_OR_RETURN(
          r, RegisterNodeMatches(ctx, src, ref, matches, src_d, ref_d, &putative));
    } else {
      r.failure_reason = "the pipeline rejected a scene of the pair";
    }
    RegistrationRecord rec = MakeRecord(pair, view.moved, method, r, putative, geo, src, ref);
    if (aligned) rec.align_ms = aligned->embed_ms + aligned->match_ms;
    r.elapsed_ms += rec.align_ms;  // a mosaic reusing this edge pays for the node matching too
    out.registrations.push_back(std::move(rec));
    out.results.emplace_back(method, std::move(r));
  }
  if (cfg.verified) {
    RegistrationResult r;
    putative.clear();
    SGALIGN_ASSIGN_OR_RETURN(std::optional<RegistrationResult> registered,
                             RegisterThroughPipeline(ctx, src, ref));
    if (registered) {
      r = std::move(*registered);
    } else {
      r.failure_reason = "the pipeline rejected a scene of the pair";
    }
    // Its correspondences stay inside the pipeline (the ICP path has none): IR and FMR are the
    // paper's methods' (k1, k2, ...).
    RegistrationRecord rec = MakeRecord(pair, view.moved, "verified", r, {}, geo, src, ref);
    rec.seed = RegistrationSeedName(r.seed);
    if (verified) rec.align_ms = verified->embed_ms + verified->match_ms;
    out.registrations.push_back(std::move(rec));
  }
  if (cfg.anchors) {
    std::vector<ObjectMatch> matches;
    for (std::int32_t id : pair.anchor_ids) {
      if (src.FindObject(id) != nullptr && ref.FindObject(id) != nullptr)
        matches.emplace_back(id, id);
    }
    SGALIGN_ASSIGN_OR_RETURN(RegistrationResult r,
                             RegisterNodeMatches(ctx, src, ref, matches, src_d, ref_d, &putative));
    out.registrations.push_back(
        MakeRecord(pair, view.moved, "anchors", r, putative, geo, src, ref));
  }
  if (cfg.full_cloud_baseline) {
    out.registrations.push_back(MakeRecord(pair, view.moved, "full_cloud", full.registration,
                                           full_putative, geo, src, ref));
    out.results.emplace_back("full_cloud", full.registration);
  }
  return out;
}

// Picks `n` of `size` indices with a seeded shuffle, returned ascending (all when n >= size).
std::vector<std::size_t> SampleIndices(std::size_t size, std::size_t n, std::uint64_t seed) {
  std::vector<std::size_t> idx(size);
  std::iota(idx.begin(), idx.end(), 0);
  if (n >= size) return idx;
  std::mt19937_64 rng(seed);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(n);
  std::sort(idx.begin(), idx.end());
  return idx;
}

struct ScanSubscenes {
  const SceneGraph* scan = nullptr;
  std::vector<std::string> ids;  // by sub-scene index; ids.front() is the mosaic's origin
};

// Descriptors of the sub-scenes one unit of work needs, computed when first asked for.
class DescriptorStore {
 public:
  DescriptorStore(const SettingView& view, const RegistrationConfig& rc, bool objects)
      : view_(view), rc_(rc), objects_(objects) {}
  const SceneDescriptors& Get(const std::string& id) {
    auto it = store_.find(id);
    if (it == store_.end())
      it = store_.emplace(id, DescribeScene(view_.Scene(id), rc_, objects_)).first;
    return it->second;
  }

 private:
  const SettingView& view_;
  const RegistrationConfig& rc_;
  const bool objects_;
  std::unordered_map<std::string, SceneDescriptors> store_;
};

StatusOr<std::vector<MosaicRecord>> EvaluateMosaic(const EvalContext& ctx, const SettingView& view,
                                                   const ScanSubscenes& scan,
                                                   const RegistrationCache& cache,
                                                   DescriptorStore& descriptors) {
  const GeometryEvalConfig& cfg = ctx.config;
  const int n = static_cast<int>(scan.ids.size());
  const std::string& origin_id = scan.ids.front();
  const std::string node_method = "k" + std::to_string(cfg.mosaic_top_k);
  std::vector<MosaicEdge> node_edges;
  std::vector<MosaicEdge> full_edges;
  double node_ms = 0.0;
  double full_ms = 0.0;
  const auto cached = [&](const std::string& a, const std::string& b,
                          const std::string& method) -> const RegistrationResult* {
    auto it = cache.find({a, b, method});
    return it == cache.end() ? nullptr : &it->second;
  };
  for (int i = 1; i < n; ++i) {
    const std::string& id = scan.ids[static_cast<std::size_t>(i)];
    for (const bool node : {true, false}) {
      const std::string& method = node ? node_method : std::string("full_cloud");
      MosaicEdge edge;
      if (const RegistrationResult* r = cached(id, origin_id, method)) {
        edge = {i, 0, *r, 0.F, {}};
      } else if (const RegistrationResult* back = cached(origin_id, id, method)) {
        edge = {0, i, *back, 0.F, {}};
      } else {
        const SceneGraph& src = view.Scene(id);
        const SceneGraph& ref = view.Scene(origin_id);
        const SceneDescriptors& src_d = descriptors.Get(id);
        const SceneDescriptors& ref_d = descriptors.Get(origin_id);
        edge.src_index = i;
        edge.ref_index = 0;
        if (node) {
          SGALIGN_ASSIGN_OR_RETURN(std::optional<AlignResult> aligned,
                                   AlignPair(ctx, src, ref, cfg.mosaic_top_k));
          if (aligned) {
            const std::vector<ObjectMatch> matches = TopKObjectMatches(*aligned, cfg.mosaic_top_k);
            SGALIGN_ASSIGN_OR_RETURN(edge.registration, RegisterNodeMatches(ctx, src, ref, matches,
                                                                            src_d, ref_d, nullptr));
            edge.registration.elapsed_ms += aligned->embed_ms + aligned->match_ms;
          } else {
            edge.registration.failure_reason = "the pipeline rejected a scene of the pair";
          }
        } else {
          SGALIGN_ASSIGN_OR_RETURN(FullCloudOverlap full,
                                   RegisterWholeClouds(ctx, src, ref, src_d, ref_d, nullptr));
          edge.registration = std::move(full.registration);
        }
      }
      (node ? node_ms : full_ms) += edge.registration.elapsed_ms;
      (node ? node_edges : full_edges).push_back(std::move(edge));
    }
  }

  std::vector<const PointCloud*> clouds;
  for (const std::string& id : scan.ids) clouds.push_back(&view.Scene(id).scan_cloud->points);
  const Eigen::Matrix4f to_scan = InverseRigidTransform(view.Pose(origin_id));
  const auto evaluate = [&](const std::string& method, const MosaicResult& mosaic,
                            double ms) -> StatusOr<MosaicRecord> {
    SGALIGN_ASSIGN_OR_RETURN(MergedMosaic merged, MergeMosaic(clouds, mosaic));
    const std::vector<Eigen::Vector3f> in_scan = TransformPoints(to_scan, merged.merged.xyz);
    MosaicRecord rec;
    rec.scan_id = scan.scan->scene_id;
    rec.moved = view.moved;
    rec.method = method;
    rec.subscenes = n;
    rec.placed = static_cast<int>(merged.parts.size());
    rec.ms = ms;
    SGALIGN_ASSIGN_OR_RETURN(rec.metrics, EvaluateReconstruction(in_scan, CloudOf(*scan.scan)));
    return rec;
  };
  std::vector<MosaicRecord> records;
  MosaicConfig direct;
  direct.allow_chaining = false;  // the paper's protocol: every sub-scene to the origin
  SGALIGN_ASSIGN_OR_RETURN(MosaicResult node_mosaic, CombineToOrigin(n, node_edges, 0, direct));
  SGALIGN_ASSIGN_OR_RETURN(MosaicRecord node_rec, evaluate("sgaligner", node_mosaic, node_ms));
  records.push_back(std::move(node_rec));
  SGALIGN_ASSIGN_OR_RETURN(MosaicResult full_mosaic, CombineToOrigin(n, full_edges, 0, direct));
  SGALIGN_ASSIGN_OR_RETURN(MosaicRecord full_rec, evaluate("full_cloud", full_mosaic, full_ms));
  records.push_back(std::move(full_rec));
  MosaicResult truth;
  for (const std::string& id : scan.ids) truth.poses.emplace_back(view.GroundTruth(id, origin_id));
  SGALIGN_ASSIGN_OR_RETURN(MosaicRecord truth_rec, evaluate("ground_truth", truth, 0.0));
  records.push_back(std::move(truth_rec));
  return records;
}

// A sub-scene's descriptors, or none where nothing of the pair's evaluation needs them (the
// overlap check without the full-cloud baseline: registration then is off, as validated).
const SceneDescriptors& Described(const GeometryEvalConfig& cfg, DescriptorStore& descriptors,
                                  const std::string& id) {
  static const SceneDescriptors kNone;
  return cfg.full_cloud_baseline ? descriptors.Get(id) : kNone;
}

// One scan's share of a setting: its chosen overlapping pairs and its mosaic, so that each of
// its sub-scenes is described once and the descriptors are dropped when the scan is done.
struct ScanWork {
  const ScanSubscenes* scan = nullptr;
  std::vector<std::size_t> pairs;  // indices into the chosen overlapping pairs
  bool mosaic = false;
  std::vector<PairOutcome> outcomes;  // per entry of `pairs`
  std::vector<MosaicRecord> mosaics;
};

Status EvaluateScan(const EvalContext& ctx, const SettingView& view,
                    const std::vector<const SubscenePair*>& chosen, ScanWork& work) {
  const GeometryEvalConfig& cfg = ctx.config;
  DescriptorStore descriptors(view, cfg.registration_config, cfg.registration || cfg.mosaicking);
  RegistrationCache cache;
  for (std::size_t i : work.pairs) {
    const SubscenePair& pair = *chosen[i];
    SGALIGN_ASSIGN_OR_RETURN(
        PairOutcome o, EvaluatePair(ctx, view, pair, true, Described(cfg, descriptors, pair.src_id),
                                    Described(cfg, descriptors, pair.ref_id)));
    for (auto& [method, r] : o.results) {
      cache.emplace(std::make_tuple(pair.src_id, pair.ref_id, method), std::move(r));
    }
    o.results.clear();
    if (!cfg.registration) o.registrations.clear();
    work.outcomes.push_back(std::move(o));
  }
  if (work.mosaic) {
    SGALIGN_ASSIGN_OR_RETURN(work.mosaics,
                             EvaluateMosaic(ctx, view, *work.scan, cache, descriptors));
  }
  return Status::Ok();
}

Status EvaluateSetting(const EvalContext& ctx, bool moved, const std::vector<ScanSubscenes>& scans,
                       GeometryEvalResult* result) {
  const GeometryEvalConfig& cfg = ctx.config;
  SettingView view;
  view.moved = moved;
  view.split = &ctx.split;
  if (moved) {
    view.moved_scenes.reserve(ctx.split.subscenes.size());
    for (const SceneGraph& g : ctx.split.subscenes) {
      view.moved_scenes.push_back(
          TransformedSceneGraph(g, ctx.split.moved_transforms.at(g.scene_id)));
    }
  }
  const std::string setting(SettingName(moved));

  // Overlapping pairs (a sample when max_pairs is set), grouped by the scan of their source.
  std::vector<const SubscenePair*> chosen;
  if (cfg.overlap_check || cfg.registration) {
    for (std::size_t i : SampleIndices(
             ctx.split.pairs.size(),
             cfg.max_pairs > 0 ? static_cast<std::size_t>(cfg.max_pairs) : ctx.split.pairs.size(),
             cfg.seed)) {
      chosen.push_back(&ctx.split.pairs[i]);
    }
  }
  std::unordered_map<std::string, std::size_t> scan_position;
  for (std::size_t s = 0; s < scans.size(); ++s) scan_position[scans[s].scan->scene_id] = s;
  std::vector<ScanWork> scan_work(scans.size());
  for (std::size_t s = 0; s < scans.size(); ++s) scan_work[s].scan = &scans[s];
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    scan_work[scan_position.at(ctx.scan_of_subscene.at(chosen[i]->src_id)->scene_id)]
        .pairs.push_back(i);
  }
  if (cfg.mosaicking) {
    int mosaics = 0;
    for (ScanWork& w : scan_work) {
      if (w.scan->ids.size() < 2) continue;
      if (cfg.max_scans > 0 && mosaics >= cfg.max_scans) break;
      w.mosaic = true;
      ++mosaics;
    }
  }
  std::erase_if(scan_work, [](const ScanWork& w) { return w.pairs.empty() && !w.mosaic; });
  const int num_scans = static_cast<int>(scan_work.size());
  SGALIGN_RETURN_IF_ERROR(ParallelFor(
      num_scans, cfg.threads,
      [&](int i) {
        return EvaluateScan(ctx, view, chosen, scan_work[static_cast<std::size_t>(i)]);
      },
      [&](int done) {
        if (cfg.progress) cfg.progress("scans (" + setting + ")", done, num_scans);
      }));

  // As many non-overlapping pairs (different scans) for the overlap check.
  std::vector<const SubscenePair*> negatives;
  if (cfg.overlap_check) {
    for (std::size_t i :
         SampleIndices(ctx.split.non_overlapping_pairs.size(), chosen.size(), cfg.seed + 1)) {
      negatives.push_back(&ctx.split.non_overlapping_pairs[i]);
    }
  }
  std::vector<PairOutcome> negative_outcomes(negatives.size());
  const int num_negatives = static_cast<int>(negatives.size());
  SGALIGN_RETURN_IF_ERROR(ParallelFor(
      num_negatives, cfg.threads,
      [&](int i) -> Status {
        const SubscenePair& pair = *negatives[static_cast<std::size_t>(i)];
        DescriptorStore descriptors(view, cfg.registration_config, false);
        SGALIGN_ASSIGN_OR_RETURN(
            negative_outcomes[static_cast<std::size_t>(i)],
            EvaluatePair(ctx, view, pair, false, Described(cfg, descriptors, pair.src_id),
                         Described(cfg, descriptors, pair.ref_id)));
        return Status::Ok();
      },
      [&](int done) {
        if (cfg.progress)
          cfg.progress("non-overlapping pairs (" + setting + ")", done, num_negatives);
      }));

  // Records in the order of the chosen pairs, then the non-overlapping ones, then the mosaics.
  std::vector<PairOutcome*> by_pair(chosen.size(), nullptr);
  for (ScanWork& w : scan_work) {
    for (std::size_t j = 0; j < w.pairs.size(); ++j) by_pair[w.pairs[j]] = &w.outcomes[j];
  }
  for (PairOutcome* o : by_pair) {
    if (o->overlap) {
      o->overlap->room = RoomOf(ctx.split, o->overlap->src_id);
      result->overlap.push_back(std::move(*o->overlap));
    }
    if (o->skipped) ++result->skipped_pairs;
    for (auto& r : o->registrations) {
      r.room = RoomOf(ctx.split, r.src_id);
      result->registration.push_back(std::move(r));
    }
  }
  for (PairOutcome& o : negative_outcomes) {
    if (o.overlap) {
      o.overlap->room = RoomOf(ctx.split, o.overlap->src_id);
      result->overlap.push_back(std::move(*o.overlap));
    }
  }
  for (ScanWork& w : scan_work) {
    for (auto& m : w.mosaics) result->mosaic.push_back(std::move(m));
  }
  return Status::Ok();
}

// ---- JSON ----

nlohmann::json DecisionJson(const DecisionMetrics& m) {
  return {{"precision", m.precision}, {"recall", m.recall},      {"f1", m.f1},
          {"tp", m.true_positives},   {"fp", m.false_positives}, {"fn", m.false_negatives},
          {"tn", m.true_negatives}};
}

std::string ThresholdKey(float t) { return fmt::format("{:g}", t); }

nlohmann::json CurveJson(std::span<const float> values, std::span<const std::uint8_t> labels,
                         const std::vector<float>& thresholds) {
  nlohmann::json j;
  for (float t : thresholds) {
    j["thresholds"][ThresholdKey(t)] =
        DecisionJson(ScoreOverlapDecisions(values, labels, t).value());
  }
  const std::vector<CurvePoint> curve = PrecisionRecallCurve(values, labels).value();
  j["average_precision"] = AveragePrecision(curve);
  nlohmann::json points = nlohmann::json::array();
  CurvePoint best;
  for (const CurvePoint& p : curve) {
    points.push_back({p.min_value, p.precision, p.recall, p.f1});
    if (p.f1 > best.f1) best = p;
  }
  j["best_f1"] = {{"min_value", best.min_value},
                  {"precision", best.precision},
                  {"recall", best.recall},
                  {"f1", best.f1}};
  j["curve"] = {{"columns", {"min_value", "precision", "recall", "f1"}}, {"points", points}};
  return j;
}

nlohmann::json OverlapJson(const std::vector<OverlapRecord>& records,
                           const GeometryEvalConfig& cfg) {
  nlohmann::json out = nlohmann::json::object();
  for (const bool moved : {false, true}) {
    std::vector<float> xi;
    std::vector<float> baseline;
    std::vector<std::uint8_t> labels;
    double embed = 0.0;
    double match = 0.0;
    double full = 0.0;
    int positives = 0;
    int rejected = 0;
    for (const OverlapRecord& r : records) {
      if (r.moved != moved) continue;
      xi.push_back(r.xi);
      baseline.push_back(r.baseline_value);
      labels.push_back(r.overlapping ? 1 : 0);
      embed += r.embed_ms;
      match += r.match_ms;
      full += r.baseline_ms;
      positives += r.overlapping ? 1 : 0;
      rejected += r.rejected ? 1 : 0;
    }
    if (labels.empty()) continue;
    const double n = static_cast<double>(labels.size());
    nlohmann::json s;
    s["pairs"] = {{"overlapping", positives},
                  {"non_overlapping", static_cast<int>(labels.size()) - positives},
                  {"rejected_by_pipeline", rejected}};
    s["sgaligner"] = CurveJson(xi, labels, cfg.xi_thresholds);
    s["sgaligner"]["value"] = "xi";
    s["sgaligner"]["ms_per_pair"] = {
        {"embedding", embed / n}, {"matching", match / n}, {"total", (embed + match) / n}};
    if (cfg.verified) {
      std::vector<float> value;
      std::vector<std::uint8_t> decided;
      double ms = 0.0;
      for (const OverlapRecord& r : records) {
        if (r.moved != moved) continue;
        const bool enough =
            r.verified && r.consistent_assigned >= cfg.verified_align.min_consistent;
        value.push_back(enough ? r.coverage : 0.F);
        decided.push_back(r.verified_overlapping ? 1 : 0);
        ms += r.verified_ms;
      }
      // The decision itself (verified, >= min_consistent, coverage > min_coverage), and the
      // curve over the coverage for calibrating min_coverage.
      std::vector<float> as_value(decided.begin(), decided.end());
      s["verified"] = CurveJson(value, labels, {cfg.verified_align.min_coverage});
      s["verified"]["value"] = "coverage";
      s["verified"]["decision"] =
          DecisionJson(ScoreOverlapDecisions(as_value, labels, 0.5F).value());
      s["verified"]["min_consistent"] = cfg.verified_align.min_consistent;
      s["verified"]["ms_per_pair"] = {{"total", ms / n}};
    }
    if (cfg.full_cloud_baseline) {
      s["full_cloud"] = CurveJson(baseline, labels, {cfg.baseline_threshold});
      s["full_cloud"]["value"] = "inlier_ratio";
      s["full_cloud"]["ms_per_pair"] = {{"total", full / n}};
      s["speedup"] = Ratio(full, embed + match);
    }
    out[std::string(SettingName(moved))] = s;
  }
  return out;
}

nlohmann::json SummaryJson(const RegistrationSummary& s) {
  return {{"pairs", s.pairs},
          {"estimated", s.estimated},
          {"rr", s.registration_recall},
          {"fmr", s.feature_match_recall},
          {"mean_ir", s.mean_inlier_ratio},
          {"rre", s.mean_rre_deg},
          {"rte", s.mean_rte_cm},
          {"cd", s.mean_chamfer},
          {"rre_recalled", s.mean_rre_deg_recalled},
          {"rte_recalled", s.mean_rte_cm_recalled}};
}

nlohmann::json RegistrationJson(const std::vector<RegistrationRecord>& records) {
  struct Cell {
    RegistrationMetricsAccumulator overall;
    GroupedSums registered_by_room;  // RR's 95 % interval by room
    std::array<RegistrationMetricsAccumulator, kRegistrationOverlapRanges.size()> per_range;
    double align_ms = 0.0;
    double registration_ms = 0.0;
    int n = 0;
  };
  std::map<std::pair<bool, std::string>, Cell> cells;
  for (const RegistrationRecord& r : records) {
    Cell& c = cells[{r.moved, r.method}];
    c.overall.Add(r.metrics);
    c.registered_by_room.Add(r.room, r.metrics.registered ? 1.0 : 0.0);
    const int range = RegistrationOverlapRange(r.overlap);
    if (range >= 0) c.per_range[static_cast<std::size_t>(range)].Add(r.metrics);
    c.align_ms += r.align_ms;
    c.registration_ms += r.registration_ms;
    ++c.n;
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, c] : cells) {
    nlohmann::json j = SummaryJson(c.overall.Finish());
    j["rr_ci"] = c.registered_by_room.Bootstrap95();
    const double n = std::max(1, c.n);
    j["ms_per_pair"] = (c.align_ms + c.registration_ms) / n;
    j["align_ms_per_pair"] = c.align_ms / n;
    j["registration_ms_per_pair"] = c.registration_ms / n;
    for (std::size_t b = 0; b < kRegistrationOverlapRanges.size(); ++b) {
      j["per_overlap"][kRegistrationOverlapRanges[b]] = SummaryJson(c.per_range[b].Finish());
    }
    out[std::string(SettingName(key.first))][key.second] = j;
  }
  return out;
}

nlohmann::json MosaicJson(const std::vector<MosaicRecord>& records) {
  struct Cell {
    int scans = 0, subscenes = 0, placed = 0;
    double acc = 0, comp = 0, precision = 0, recall = 0, f1 = 0, ms = 0;
  };
  std::map<std::pair<bool, std::string>, Cell> cells;
  for (const MosaicRecord& r : records) {
    Cell& c = cells[{r.moved, r.method}];
    ++c.scans;
    c.subscenes += r.subscenes;
    c.placed += r.placed;
    c.acc += r.metrics.accuracy;
    c.comp += r.metrics.completeness;
    c.precision += r.metrics.precision;
    c.recall += r.metrics.recall;
    c.f1 += r.metrics.f1;
    c.ms += r.ms;
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, c] : cells) {
    const double n = std::max(1, c.scans);
    out[std::string(SettingName(key.first))][key.second] = {
        {"scans", c.scans},       {"subscenes", c.subscenes}, {"placed", c.placed},
        {"acc", c.acc / n},       {"comp", c.comp / n},       {"precision", c.precision / n},
        {"recall", c.recall / n}, {"f1", c.f1 / n},           {"ms_per_scan", c.ms / n}};
  }
  return out;
}

// ---- Markdown ----

std::string Caption(const nlohmann::json& report) {
  if (!report.contains("meta")) return {};
  const nlohmann::json& m = report["meta"];
  const auto field = [&](const char* k) -> std::string {
    if (!m.contains(k)) return "?";
    return m[k].is_string() ? m[k].get<std::string>() : m[k].dump();
  };
  return fmt::format("\n_Command: `{}`; preset {}, seed {}; {}._\n", field("command"),
                     field("preset"), field("seed"), field("machine"));
}

double Num(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

std::string Pct(double fraction) { return fmt::format("{:.2f}", 100.0 * fraction); }

// RR in per cent and, where the section has it, its 95 % interval by room.
std::string RecallPct(const nlohmann::json& m) {
  std::string out = Pct(m.value("rr", 0.0));
  const auto it = m.find("rr_ci");
  if (it != m.end() && it->is_array() && it->size() == 2) {
    out += fmt::format(" [{}, {}]", Pct((*it)[0].get<double>()), Pct((*it)[1].get<double>()));
  }
  return out;
}

const char* MethodTitle(const std::string& method) {
  if (method == "k1") return "SGAligner, K = 1";
  if (method == "k2") return "SGAligner, K = 2";
  if (method == "k3") return "SGAligner, K = 3";
  if (method == "anchors") return "Ground-truth node matches";
  if (method == "verified") return "SGAligner, verified one-to-one";
  if (method == "full_cloud") return "Full-cloud baseline (FPFH + RANSAC)";
  if (method == "sgaligner") return "SGAligner";
  if (method == "ground_truth") return "Ground-truth poses";
  return "?";
}

std::vector<std::string> OrderedMethods(const nlohmann::json& setting) {
  static const char* kOrder[] = {"k1",      "k2",        "k3",         "verified",
                                 "anchors", "sgaligner", "full_cloud", "ground_truth"};
  std::vector<std::string> methods;
  for (const char* m : kOrder) {
    if (setting.contains(m)) methods.emplace_back(m);
  }
  return methods;
}

std::string SettingTitle(const std::string& s) { return s == "moved" ? "moved" : "same frame"; }

// The section's settings in report order (the paper's same frame first); JSON keys are sorted.
std::vector<std::pair<std::string, const nlohmann::json*>> Settings(const nlohmann::json& section) {
  std::vector<std::pair<std::string, const nlohmann::json*>> out;
  for (const char* name : {"same_frame", "moved"}) {
    if (section.contains(name) && section[name].is_object()) out.emplace_back(name, &section[name]);
  }
  return out;
}

}  // namespace

StatusOr<DecisionMetrics> ScoreOverlapDecisions(std::span<const float> values,
                                                std::span<const std::uint8_t> labels,
                                                float threshold) {
  if (values.size() != labels.size()) {
    return InvalidArgument("overlap decisions: {} values but {} labels", values.size(),
                           labels.size());
  }
  DecisionMetrics m;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const bool predicted = values[i] > threshold;
    const bool truth = labels[i] != 0;
    if (predicted && truth)
      ++m.true_positives;
    else if (predicted)
      ++m.false_positives;
    else if (truth)
      ++m.false_negatives;
    else
      ++m.true_negatives;
  }
  m.precision = Ratio(m.true_positives, m.true_positives + m.false_positives);
  m.recall = Ratio(m.true_positives, m.true_positives + m.false_negatives);
  m.f1 = Ratio(2.0 * m.precision * m.recall, m.precision + m.recall);
  return m;
}

StatusOr<std::vector<CurvePoint>> PrecisionRecallCurve(std::span<const float> values,
                                                       std::span<const std::uint8_t> labels) {
  if (values.size() != labels.size()) {
    return InvalidArgument("precision/recall curve: {} values but {} labels", values.size(),
                           labels.size());
  }
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return values[a] > values[b]; });
  const int positives = static_cast<int>(
      std::count_if(labels.begin(), labels.end(), [](std::uint8_t l) { return l != 0; }));
  std::vector<CurvePoint> curve;
  int tp = 0;
  int predicted = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    tp += labels[order[i]] != 0 ? 1 : 0;
    ++predicted;
    if (i + 1 < order.size() && values[order[i + 1]] == values[order[i]]) continue;  // ties
    CurvePoint p;
    p.min_value = values[order[i]];
    p.precision = Ratio(tp, predicted);
    p.recall = Ratio(tp, positives);
    p.f1 = Ratio(2.0 * p.precision * p.recall, p.precision + p.recall);
    curve.push_back(p);
  }
  return curve;
}

double AveragePrecision(std::span<const CurvePoint> curve) {
  double ap = 0.0;
  double previous_recall = 0.0;
  for (const CurvePoint& p : curve) {
    ap += (p.recall - previous_recall) * p.precision;
    previous_recall = p.recall;
  }
  return ap;
}

int RegistrationOverlapRange(double overlap) {
  const double pct = overlap * 100.0;
  if (pct < 10.0) return -1;
  if (pct < 30.0) return 0;
  if (pct < 60.0) return 1;
  return 2;
}

Status ValidateGeometryEvalConfig(const GeometryEvalConfig& c) {
  if (!c.same_frame && !c.moved) return InvalidArgument("geometry eval: no frame setting selected");
  for (int k : c.top_k) {
    if (k < 1) return InvalidArgument("geometry eval: top_k values must be >= 1 (got {})", k);
  }
  if (c.registration && c.top_k.empty() && !c.verified) {
    return InvalidArgument("geometry eval: registration with no top_k and no verified method");
  }
  if (c.mosaic_top_k < 1) return InvalidArgument("geometry eval: mosaic_top_k must be >= 1");
  for (float t : c.xi_thresholds) {
    if (!std::isfinite(t)) return InvalidArgument("geometry eval: xi thresholds must be finite");
  }
  if (!std::isfinite(c.baseline_threshold)) {
    return InvalidArgument("geometry eval: baseline_threshold must be finite");
  }
  // Without the baseline no descriptors are computed: the paper's top-K fits and the anchors
  // need them, and the report compares them and the mosaics with it. The pipeline's verified
  // registration alone (the tuning command's) computes what it needs itself.
  const bool descriptor_methods = !c.top_k.empty() || c.anchors;
  if (!c.full_cloud_baseline && (c.mosaicking || (c.registration && descriptor_methods))) {
    return InvalidArgument(
        "geometry eval: registration (but the verified one alone, with no top_k and no anchors) "
        "and mosaicking compare with the full-cloud baseline; it can be left out of an overlap "
        "check or of the verified registration on its own");
  }
  if (!(c.min_fitness >= 0.F && c.min_fitness <= 1.F)) {
    return InvalidArgument("geometry eval: min_fitness {} is out of range 0..1", c.min_fitness);
  }
  if (c.max_pairs < 0 || c.max_scans < 0) {
    return InvalidArgument("geometry eval: max_pairs and max_scans must be >= 0");
  }
  if (c.threads < 1)
    return InvalidArgument("geometry eval: threads must be >= 1 (got {})", c.threads);
  return ValidateRegistrationConfig(c.registration_config);
}

StatusOr<GeometryEvalResult> EvaluateGeometry(const std::filesystem::path& dataset_root,
                                              const AlignmentPipeline& pipeline,
                                              const GeometryEvalConfig& config) {
  SGALIGN_RETURN_IF_ERROR(ValidateGeometryEvalConfig(config));
  SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit split, LoadBenchmarkSplit(dataset_root, config.split));
  SGALIGN_ASSIGN_OR_RETURN(std::vector<SceneGraph> scans,
                           LoadBenchmarkScans(dataset_root, config.split));
  EvalContext ctx{config, pipeline, split, {}};
  std::unordered_map<std::string, std::size_t> scan_index;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    if (!scans[i].scan_cloud || scans[i].scan_cloud->points.empty()) {
      return InvalidArgument("{}: scan {} has no points", dataset_root.string(), scans[i].scene_id);
    }
    scan_index[scans[i].scene_id] = i;
  }
  std::vector<ScanSubscenes> by_scan(scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) by_scan[i].scan = &scans[i];
  for (const SceneGraph& g : split.subscenes) {
    auto it = scan_index.find(ScanIdOf(g.scene_id));
    if (it == scan_index.end()) {
      return InvalidArgument("{}: sub-scene {} belongs to no scan of the {} split",
                             dataset_root.string(), g.scene_id, config.split);
    }
    if (!g.scan_cloud || g.scan_cloud->points.empty()) {
      return InvalidArgument("{}: sub-scene {} has no cloud", dataset_root.string(), g.scene_id);
    }
    ctx.scan_of_subscene[g.scene_id] = &scans[it->second];
    by_scan[it->second].ids.push_back(g.scene_id);
  }
  for (ScanSubscenes& s : by_scan) {
    std::sort(s.ids.begin(), s.ids.end(), [](const std::string& a, const std::string& b) {
      return SubsceneIndexOf(a) < SubsceneIndexOf(b);
    });
  }

  GeometryEvalResult result;
  result.config = config;
  result.config.progress = nullptr;
  for (const bool moved : {false, true}) {
    if (moved ? !config.moved : !config.same_frame) continue;
    SGALIGN_RETURN_IF_ERROR(EvaluateSetting(ctx, moved, by_scan, &result));
  }
  return result;
}

nlohmann::json GeometryEvalJson(const GeometryEvalResult& result) {
  const GeometryEvalConfig& cfg = result.config;
  nlohmann::json j = nlohmann::json::object();
  if (cfg.overlap_check) j["overlap_check"] = OverlapJson(result.overlap, cfg);
  if (cfg.registration) {
    j["registration"] = RegistrationJson(result.registration);
    j["registration"]["skipped_pairs"] = result.skipped_pairs;
  }
  if (cfg.mosaicking) {
    j["mosaicking"] = MosaicJson(result.mosaic);
    j["mosaicking"]["top_k"] = cfg.mosaic_top_k;
  }
  const RegistrationConfig& rc = cfg.registration_config;
  j["geometry_parameters"] = {
      {"voxel_size", rc.features.voxel_size},
      {"normal_radius", rc.features.normal_radius},
      {"feature_radius", rc.features.feature_radius},
      {"inlier_threshold", rc.ransac.inlier_threshold},
      {"confidence", rc.ransac.confidence},
      {"estimator", rc.estimator == RobustEstimator::kRansac ? "own" : "pcl"},
      {"icp", rc.refine_icp},
      {"planar_object_thickness", rc.planar_object_thickness},
      {"modalities", cfg.modalities},
      {"max_pairs", cfg.max_pairs},
      {"threads", cfg.threads}};
  return j;
}

std::string RenderGeometryMarkdown(const nlohmann::json& report) {
  std::string md;
  const std::string caption = Caption(report);
  if (report.contains("overlap_check")) {
    for (const auto& [setting, section] : Settings(report["overlap_check"])) {
      const nlohmann::json& s = *section;
      md += fmt::format("\n### Overlap check ({})\n\n", SettingTitle(setting));
      md += fmt::format("{} overlapping and {} non-overlapping pairs.\n\n",
                        s["pairs"].value("overlapping", 0), s["pairs"].value("non_overlapping", 0));
      md +=
          "| Method | Threshold | Precision (%) | Recall (%) | F1 (%) | AP | Best F1 (%) | ms per "
          "pair |\n";
      md += "|---|---|---|---|---|---|---|---|\n";
      for (const char* method : {"sgaligner", "full_cloud"}) {
        const nlohmann::json& m = s[method];
        const nlohmann::json& t = m["ms_per_pair"];
        const std::string ms =
            std::string(method) == "sgaligner"
                ? fmt::format("{:.1f} ({:.1f} embedding + {:.1f} matching)", Num(t, "total"),
                              Num(t, "embedding"), Num(t, "matching"))
                : fmt::format("{:.1f}", Num(t, "total"));
        for (const auto& [threshold, d] : m["thresholds"].items()) {
          md += fmt::format(
              "| {} | {} > {} | {} | {} | {} | {:.3f} | {} | {} |\n",
              std::string(method) == "sgaligner" ? "SGAligner" : "Full cloud (FPFH + RANSAC)",
              m.value("value", ""), threshold, Pct(Num(d, "precision")), Pct(Num(d, "recall")),
              Pct(Num(d, "f1")), Num(m, "average_precision"), Pct(Num(m["best_f1"], "f1")), ms);
        }
      }
      if (s.contains("verified")) {
        const nlohmann::json& v = s["verified"];
        const nlohmann::json& d = v["decision"];
        md += fmt::format(
            "| SGAligner, verified | >= {} consistent, coverage > {} | {} | {} | {} | "
            "{:.3f} | {} (coverage >= {:.2f}) | {:.1f} |\n",
            v.value("min_consistent", 0), v["thresholds"].begin().key(), Pct(Num(d, "precision")),
            Pct(Num(d, "recall")), Pct(Num(d, "f1")), Num(v, "average_precision"),
            Pct(Num(v["best_f1"], "f1")), Num(v["best_f1"], "min_value"),
            Num(v["ms_per_pair"], "total"));
      }
      md +=
          fmt::format("\nFull-cloud time / SGAligner time per pair: {:.2f}x.\n", Num(s, "speedup"));
      md += caption;
    }
  }
  if (report.contains("registration")) {
    for (const auto& [setting, section] : Settings(report["registration"])) {
      const nlohmann::json& s = *section;
      md += fmt::format("\n### Registration ({})\n\n", SettingTitle(setting));
      md +=
          "| Method | Overlap | Pairs | CD | RRE (°) | RTE (cm) | FMR (%) | RR (%) | ms per pair "
          "|\n";
      md += "|---|---|---|---|---|---|---|---|---|\n";
      const auto row = [&](const std::string& method, const std::string& range,
                           const nlohmann::json& m, const std::string& ms) {
        md += fmt::format("| {} | {} | {} | {:.5f} | {:.3f} | {:.2f} | {} | {} | {} |\n",
                          MethodTitle(method), range, m.value("pairs", 0), Num(m, "cd"),
                          Num(m, "rre"), Num(m, "rte"), Pct(Num(m, "fmr")), RecallPct(m), ms);
      };
      for (const std::string& method : OrderedMethods(s)) {
        row(method, "all", s[method], fmt::format("{:.1f}", Num(s[method], "ms_per_pair")));
      }
      for (const char* range : kRegistrationOverlapRanges) {
        for (const std::string& method : OrderedMethods(s)) {
          const nlohmann::json& m = s[method]["per_overlap"][range];
          if (m.value("pairs", 0) > 0) row(method, std::string(range) + " %", m, "");
        }
      }
      md +=
          "\nCD, RRE and RTE are means over the pairs with an estimate; RR: RMSE < 0.2 m; "
          "FMR: inlier ratio (10 cm) > 5 %. ms per pair includes embedding and matching for "
          "SGAligner.\n";
      md += caption;
    }
  }
  if (report.contains("mosaicking")) {
    for (const auto& [setting, section] : Settings(report["mosaicking"])) {
      const nlohmann::json& s = *section;
      md += fmt::format("\n### Mosaicking ({})\n\n", SettingTitle(setting));
      md +=
          "| Method | Scans | Placed / sub-scenes | Acc (m) | Comp (m) | Precision (%) | Recall "
          "(%) | F1 (%) | ms per scan |\n";
      md += "|---|---|---|---|---|---|---|---|---|\n";
      for (const std::string& method : OrderedMethods(s)) {
        const nlohmann::json& m = s[method];
        md += fmt::format("| {} | {} | {} / {} | {:.4f} | {:.4f} | {} | {} | {} | {:.1f} |\n",
                          MethodTitle(method), m.value("scans", 0), m.value("placed", 0),
                          m.value("subscenes", 0), Num(m, "acc"), Num(m, "comp"),
                          Pct(Num(m, "precision")), Pct(Num(m, "recall")), Pct(Num(m, "f1")),
                          Num(m, "ms_per_scan"));
      }
      md += fmt::format(
          "\nEvery sub-scene of a scan registered to its first sub-scene (SGAligner: K = {}), "
          "compared with the whole scan at 0.05 m; ground-truth poses show what the sub-scenes "
          "cover at best.\n",
          report["mosaicking"].value("top_k", 2));
      md += caption;
    }
  }
  return md;
}

}  // namespace sgalign

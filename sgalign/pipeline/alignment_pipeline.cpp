// The real AlignmentPipeline: pre-processing (sgalign/preprocess) -> SGAligner model
// (sgalign/model) -> node matching (sgalign/matching) -> registration and mosaicking
// (sgalign/geometry).
#include <algorithm>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <utility>

#include "sgalign/geometry/local_features.h"
#include "sgalign/geometry/mosaic.h"
#include "sgalign/geometry/registration.h"
#include "sgalign/io/labelled_cloud.h"
#include "sgalign/matching/match_verification.h"
#include "sgalign/matching/node_matching.h"
#include "sgalign/matching/pair_screening.h"
#include "sgalign/model/sgaligner_model.h"
#include "sgalign/pipeline/feature_cache.h"
#include "sgalign/pipeline/options.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/pipeline/pose_search.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "sgalign/preprocess/scene_features_builder.h"

namespace sgalign {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Fills the verification, assignment and verified overlap decision of `result` (rows -> ids).
void ApplyVerification(const VerifiedMatching& v, const SceneFeatures& src,
                       const SceneFeatures& ref, const AlignOptions& options, AlignResult* result) {
  const auto src_id = [&](int row) { return src.object_ids[static_cast<std::size_t>(row)]; };
  const auto ref_id = [&](int row) { return ref.object_ids[static_cast<std::size_t>(row)]; };
  result->verification_attempted = options.verify;
  result->verified = v.verified;
  result->verification_failure = v.failure_reason;
  result->coarse_transform = v.transform;
  result->consistent_sources = v.consistent_sources;
  result->coverage = VerifiedCoverage(v, src.num_objects(), ref.num_objects());
  result->consistent_assigned = ConsistentAssigned(v);
  if (v.verified) {
    // Re-ranked candidates: similarity plus a consistency bonus (match_verification.h).
    for (std::size_t i = 0; i < result->matches.size(); ++i) {
      NodeMatch& m = result->matches[i];
      const std::size_t k = m.candidates.size();
      m.candidates.clear();
      for (std::size_t c = 0; c < k && c < v.ranking[i].size(); ++c) {
        const RankedCandidate& rc = v.ranking[i][c];
        m.candidates.push_back({ref_id(rc.ref_row), rc.score, rc.consistent});
      }
    }
  }
  for (std::size_t a = 0; a < v.assignment.size(); ++a) {
    const AssignedPair& p = v.assignment[a];
    result->assignment.push_back(
        {src_id(p.src_row), ref_id(p.ref_row), p.score, v.assignment_consistent[a] != 0});
  }
  for (int row : v.unmatched_src_rows) result->unmatched_source.push_back(src_id(row));
  for (int row : v.unmatched_ref_rows) result->unmatched_reference.push_back(ref_id(row));
  std::sort(result->unmatched_source.begin(), result->unmatched_source.end());
  std::sort(result->unmatched_reference.begin(), result->unmatched_reference.end());
  if (options.verify) {
    result->overlapping = VerifiedOverlap(v, src.num_objects(), ref.num_objects(),
                                          options.min_consistent, options.min_coverage);
  }
}

// The pose search's trace, and its answer where it found one: the ranking, assignment and
// transform replaced; the overlap decision and its inputs stay the first pass's.
void ApplySearch(const PoseSearchResult& found, const SceneFeatures& src, const SceneFeatures& ref,
                 const AlignOptions& options, float min_similarity, AlignResult* result) {
  for (const PoseHypothesis& h : found.hypotheses) {
    result->trace.hypotheses.push_back({std::string(PoseOriginName(h.origin)), h.start, h.transform,
                                        h.feasible, h.rounds, h.consistent_pairs, h.score});
  }
  result->trace.chosen = found.chosen;
  result->trace.frame_supported = found.frame_supported;
  if (!found.found) return;
  const bool overlapping = result->overlapping;
  const float coverage = result->coverage;
  const int consistent_assigned = result->consistent_assigned;
  result->assignment.clear();
  result->unmatched_source.clear();
  result->unmatched_reference.clear();
  ApplyVerification(found.matching, src, ref, options, result);
  result->overlapping = overlapping;
  result->coverage = coverage;
  result->consistent_assigned = consistent_assigned;
  result->min_similarity = min_similarity;
  result->refined = true;
}

// The node matches a registration used, one candidate per object pair, in source order.
std::vector<NodeMatch> MatchesUsed(const AlignResult& aligned,
                                   const std::vector<ObjectMatch>& pairs) {
  std::map<std::int32_t, const NodeMatch*> by_source;
  for (const NodeMatch& m : aligned.matches) by_source.emplace(m.src_id, &m);
  std::map<ObjectMatch, MatchCandidate> known;
  for (const AssignedMatch& a : aligned.assignment)
    known[{a.src_id, a.ref_id}] = {a.ref_id, a.score, a.consistent};
  for (const NodeMatch& m : aligned.matches) {
    for (const MatchCandidate& c : m.candidates) known[{m.src_id, c.ref_id}] = c;
  }
  std::vector<NodeMatch> out;
  for (const ObjectMatch& p : pairs) {
    if (out.empty() || out.back().src_id != p.first) {
      NodeMatch m;
      m.src_id = p.first;
      if (auto it = by_source.find(p.first); it != by_source.end()) {
        m.best_is_in_own_graph = it->second->best_is_in_own_graph;
      }
      out.push_back(std::move(m));
    }
    MatchCandidate c{p.second, 0.F, false};
    if (auto it = known.find(p); it != known.end()) c = it->second;
    out.back().candidates.push_back(c);
  }
  return out;
}

// A scene's centre for the pose graph's residuals: the mean of its object points (or of the
// objects' centroids in a graph-only scene); the frame origin when it has neither.
Eigen::Vector3f SceneCentre(const SceneGraph& scene) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t count = 0;
  for (const SceneObject& o : scene.objects) {
    for (const Eigen::Vector3f& p : o.points.xyz) sum += p.cast<double>();
    count += o.points.size();
  }
  if (count == 0) {
    for (const SceneObject& o : scene.objects) {
      if (!o.centroid) continue;
      sum += o.centroid->cast<double>();
      ++count;
    }
  }
  if (count == 0) return Eigen::Vector3f::Zero();
  return (sum / static_cast<double>(count)).cast<float>();
}

// A model with the pre-processing its metadata asks for.
struct LoadedModel {
  std::unique_ptr<model::SgalignerModel> model;
  FeatureOptions features;
};

StatusOr<LoadedModel> LoadModel(const std::string& path, const PipelineConfig& config,
                                const AttributeVocabulary& vocabulary) {
  model::ModelOptions model_options;
  model_options.threads = config.threads_per_job;
  model_options.precision = config.precision;
  LoadedModel out;
  SGALIGN_ASSIGN_OR_RETURN(out.model, model::SgalignerModel::Load(path, model_options));
  const model::ModelInfo& info = out.model->info();
  if (vocabulary.size() != info.vocab_size) {
    return FailedPrecondition("vocabulary {} has {} terms but model {} expects {}",
                              config.vocabulary_path, vocabulary.size(), path, info.vocab_size);
  }
  out.features = model::ModelFeatureOptions(info);
  return out;
}

// FPFH descriptors of one scene's objects, each computed the first time a registration of the
// scene needs it: a mosaic registers a scene against many, and the descriptor fit is the
// costly step of a rejected pose fit. The pipeline's RegistrationConfig always has the default
// FeatureConfig, so the scene's content is the whole key. Thread-safe; a returned reference
// stays valid while the entry lives (std::map nodes do not move).
//
// A scene's descriptors are 39 floats a downsampled point (point, normal, 33-bin FPFH): a few MB
// for a room's sub-scene, against about 0.1 MB of its pre-processed features, so fewer scenes
// are kept than features.
constexpr std::size_t kDescriptorCacheScenes = 64;
class SceneDescriptors {
 public:
  const LocalFeatures& Of(const SceneGraph& scene, std::int32_t id,
                          const FeatureConfig& config) const {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (auto it = kept_.find(id); it != kept_.end()) return it->second;
    }
    LocalFeatures computed = ComputeFpfhFeatures(scene.FindObject(id)->points.xyz, config);
    std::lock_guard<std::mutex> lock(mutex_);
    return kept_.try_emplace(id, std::move(computed)).first->second;
  }

 private:
  mutable std::mutex mutex_;
  mutable ObjectFeatures kept_;  // guarded by mutex_
};

// What Align needs of one scene after its features: its side of the similarities (the joint
// embedding's rows normalised, and their cosines with one another) and the objects' radii
// (ObjectRadii, for the verification).
struct EmbeddedScene {
  SimilarityRows rows;
  std::vector<float> radii;
};

class SgalignerPipeline final : public AlignmentPipeline {
 public:
  SgalignerPipeline(LoadedModel main, std::optional<LoadedModel> frame,
                    PoseSearchConfig pose_search, AttributeVocabulary vocabulary,
                    std::size_t cache_entries)
      : model_(std::move(main.model)),
        vocabulary_(std::move(vocabulary)),
        feature_options_(main.features),
        cache_(cache_entries),
        embedding_cache_(cache_entries),
        pose_search_(pose_search),
        frame_cache_(frame ? cache_entries : 0),
        screening_cache_(cache_entries),
        descriptor_cache_(std::min(cache_entries, kDescriptorCacheScenes)) {
    if (frame) {
      frame_model_ = std::move(frame->model);
      frame_feature_options_ = frame->features;
    }
  }

  PipelineCacheStats cache_stats() const override { return cache_.stats(); }
  std::string model_variant() const override { return model_->info().variant; }

  // An align request's options and scenes checked against this model; the modalities asked for.
  StatusOr<model::Modalities> CheckAlignRequest(const SceneGraph& source,
                                                const SceneGraph& reference,
                                                const AlignOptions& options) const {
    if (options.top_k < 1)
      return InvalidArgument("top_k must be at least 1, got {}", options.top_k);
    if (!options.model_variant.empty() && options.model_variant != model_->info().variant) {
      return InvalidArgument("unknown model variant '{}' (this server has '{}')",
                             options.model_variant, model_->info().variant);
    }
    SGALIGN_ASSIGN_OR_RETURN(model::Modalities requested,
                             model::Modalities::Parse(options.modalities));
    for (const SceneGraph* scene : {&source, &reference}) {
      if (!feature_options_.graph_only && scene->IsGraphOnly()) {
        return FailedPrecondition(
            "scene '{}' is a graph only (no object has points); model variant '{}' needs points: "
            "the graph-only model ({}) aligns it",
            scene->scene_id, model_->info().variant, model::kGraphModelVariant);
      }
    }
    return requested;
  }

  StatusOr<AlignResult> Align(const SceneGraph& source, const SceneGraph& reference,
                              const AlignOptions& options) const override {
    SGALIGN_ASSIGN_OR_RETURN(const model::Modalities requested,
                             CheckAlignRequest(source, reference, options));
    AlignOptions resolved = options;
    if (!resolved.min_similarity) {
      resolved.min_similarity = DefaultMinSimilarity(model_->info().variant);
    }
    const Clock::time_point start = Clock::now();
    // One fingerprint per scene, for both models' feature caches.
    const std::uint64_t src_key = SceneFingerprint(source);
    const std::uint64_t ref_key = SceneFingerprint(reference);
    // What the features drew of each scene, for the pose search's model to reuse (Search).
    SceneSamples src_samples;
    SceneSamples ref_samples;
    SGALIGN_ASSIGN_OR_RETURN(auto src,
                             Features(source, src_key, feature_options_, cache_, &src_samples));
    SGALIGN_ASSIGN_OR_RETURN(auto ref,
                             Features(reference, ref_key, feature_options_, cache_, &ref_samples));
    // Graph-only scenes whose objects are not all placed have no geometry to verify.
    const bool placed = src->object_centres.rows() == src->num_objects() &&
                        ref->object_centres.rows() == ref->num_objects();
    if (!placed) resolved.verify = false;
    SGALIGN_ASSIGN_OR_RETURN(const model::Modalities modalities, Usable(requested, placed));
    SGALIGN_ASSIGN_OR_RETURN(const MatchVerificationConfig verification,
                             MatchVerificationConfigFromOptions(resolved));
    // The paper-faithful model sees both scenes relative to the source's centre (method.md 2).
    const Eigen::Vector3f origin = src->centre;
    SGALIGN_ASSIGN_OR_RETURN(const auto src_emb,
                             Embedded(*src, src_key, origin, modalities, "source"));
    SGALIGN_ASSIGN_OR_RETURN(const auto ref_emb,
                             Embedded(*ref, ref_key, origin, modalities, "reference"));
    AlignResult result;
    result.min_similarity = *resolved.min_similarity;
    result.modalities_used = modalities.ToString();
    result.embed_ms = MillisecondsSince(start);

    const Clock::time_point match_start = Clock::now();
    const PairSimilarity sim = ComputePairSimilarity(src_emb->rows, ref_emb->rows);
    result.matches = TopKMatches(sim, src->object_ids, ref->object_ids, options.top_k);
    result.trace.similarity_matches = result.matches;
    result.alignment_score = AlignmentScore(result.matches, ref->num_objects());
    result.overlapping_by_score = result.alignment_score > options.overlap_threshold;
    result.overlapping = result.overlapping_by_score;

    const Clock::time_point verify_start = Clock::now();
    const bool sized = verification.verify && verification.size_factor > 0.F;
    SGALIGN_ASSIGN_OR_RETURN(
        const VerifiedMatching verified,
        VerifyAndAssign(sim.src_ref, src->object_centres, ref->object_centres, verification,
                        sized ? std::span<const float>(src_emb->radii) : std::span<const float>(),
                        sized ? std::span<const float>(ref_emb->radii) : std::span<const float>()));
    ApplyVerification(verified, *src, *ref, resolved, &result);
    result.trace.first_pass_matches = result.matches;
    result.trace.first_pass_assignment = result.assignment;
    result.trace.first_pass_transform = result.coarse_transform;
    result.trace.first_pass_verified = result.verified;
    result.verify_ms = MillisecondsSince(verify_start);
    // The pose search refines on points; graph-only features have none. It runs whether or
    // not the first pass verified: the first pass checks the model's matches alone, and the
    // search's own starts (the yaw grid) recover a pose its centre fit missed.
    if (options.refine && resolved.verify && !feature_options_.graph_only) {
      SGALIGN_RETURN_IF_ERROR(Search({source, src_key, &src_samples},
                                     {reference, ref_key, &ref_samples}, *src, *ref, sim, verified,
                                     modalities, verification, options, &result));
    }
    result.match_ms = MillisecondsSince(match_start);
    return result;
  }

  StatusOr<RegistrationResult> Register(const SceneGraph& source, const SceneGraph& reference,
                                        const RegisterOptions& options) const override {
    const Clock::time_point start = Clock::now();
    SGALIGN_RETURN_IF_ERROR(ValidateRegisterOptions(options));
    const RegistrationConfig config = RegistrationConfigFromOptions(options);
    SGALIGN_RETURN_IF_ERROR(ValidateRegistrationConfig(config));
    const auto register_full_clouds = [&]() {
      const PointCloud src_cloud = LabelledCloudFromSceneGraph(source).points;
      const PointCloud ref_cloud = LabelledCloudFromSceneGraph(reference).points;
      return RegisterFullClouds(src_cloud, ref_cloud, config);
    };
    if (options.method == RegistrationMethod::kFullCloud) {
      SGALIGN_ASSIGN_OR_RETURN(RegistrationResult result, register_full_clouds());
      result.elapsed_ms = MillisecondsSince(start);
      return result;
    }
    SGALIGN_ASSIGN_OR_RETURN(AlignResult aligned, Align(source, reference, options.align));
    if (feature_options_.graph_only) {
      RegistrationResult result = RegisterFromCentres(aligned, options);
      result.elapsed_ms = MillisecondsSince(start);
      return result;
    }
    SGALIGN_ASSIGN_OR_RETURN(RegistrationResult result,
                             RegisterAligned(source, reference, aligned, options, config));
    if (!result.success && options.full_cloud_fallback && aligned.overlapping) {
      // Only for pairs the overlap check accepts: between scenes that do not overlap the whole
      // clouds' best fit is a false placement, and a mosaic has many such pairs.
      SGALIGN_ASSIGN_OR_RETURN(RegistrationResult full, register_full_clouds());
      if (full.success) {
        full.seed = RegistrationSeed::kFullCloud;
        full.verified = result.verified;
        full.coarse_transform = result.coarse_transform;
        result = std::move(full);
      } else {
        result.failure_reason += "; full-cloud registration failed: " + full.failure_reason;
      }
    }
    result.elapsed_ms = MillisecondsSince(start);
    return result;
  }

  StatusOr<MosaicScreening> ScreenMosaic(std::span<const SceneGraph* const> scenes,
                                         const MosaicOptions& options) const override {
    SGALIGN_RETURN_IF_ERROR(ValidatePairScreeningConfig(options.screening));
    SGALIGN_ASSIGN_OR_RETURN(const model::Modalities requested,
                             model::Modalities::Parse(options.registration.align.modalities));
    const Clock::time_point start = Clock::now();
    MosaicScreening out;
    std::vector<std::shared_ptr<const ScreeningEmbedding>> embeddings;
    embeddings.reserve(scenes.size());
    // One key per scene content and modalities: the cached rows are that embedding's.
    const std::uint64_t modality_salt =
        std::hash<std::string>{}(requested.ToString()) * 0x9E3779B97F4A7C15ULL;
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      const SceneGraph* scene = scenes[i];
      if (scene == nullptr) return InvalidArgument("mosaic screening: scene {} is null", i);
      if (!feature_options_.graph_only && scene->IsGraphOnly()) {
        return FailedPrecondition(
            "mosaic screening: scene {} ('{}') is a graph only; model variant '{}' needs points", i,
            scene->scene_id, model_->info().variant);
      }
      out.scene_centres.push_back(SceneCentre(*scene));
      const std::uint64_t key = SceneFingerprint(*scene);
      if (auto cached = screening_cache_.Find(key ^ modality_salt)) {
        embeddings.push_back(std::move(cached));
        continue;
      }
      SGALIGN_ASSIGN_OR_RETURN(auto features, Features(*scene, key, feature_options_, cache_));
      const bool placed = features->object_centres.rows() == features->num_objects();
      SGALIGN_ASSIGN_OR_RETURN(const model::Modalities modalities, Usable(requested, placed));
      model::SceneEmbeddings emb;
      // The invariant model's rows do not depend on the origin; a world-frame model sees each
      // scene about its own centre.
      SGALIGN_RETURN_IF_ERROR(model_->Embed(*features, features->centre, modalities, &emb)
                                  .WithContext(fmt::format("mosaic screening, scene {}", i)));
      auto made = std::make_shared<const ScreeningEmbedding>(MakeScreeningEmbedding(emb.joint));
      screening_cache_.Insert(key ^ modality_salt, made);
      embeddings.push_back(std::move(made));
    }
    out.embed_ms = MillisecondsSince(start);
    std::vector<const ScreeningEmbedding*> rows;
    rows.reserve(embeddings.size());
    for (const auto& e : embeddings) rows.push_back(e.get());
    SGALIGN_ASSIGN_OR_RETURN(out.pairs, ScreenPairs(rows, options.screening));
    return out;
  }

  StatusOr<MosaicResult> CombineMosaic(
      int num_scenes, std::vector<MosaicEdge> edges, const MosaicOptions& options,
      std::span<const Eigen::Vector3f> scene_centres) const override {
    switch (options.method) {
      case MosaicMethod::kToOrigin:
        return CombineToOrigin(num_scenes, edges, options.origin_index);
      case MosaicMethod::kGlobal:
        break;
    }
    return CombineGlobal(num_scenes, edges, options.origin_index, options.pose_graph,
                         scene_centres);
  }

 private:
  // The modalities of `requested` this model can use: a point model runs what is asked (the
  // model refuses what it was not trained with); the graph-only model runs those it has, S only
  // when every object is placed.
  StatusOr<model::Modalities> Usable(model::Modalities requested, bool placed) const {
    if (!feature_options_.graph_only) return requested;
    model::Modalities usable;
    for (const model::Modality m : model::kModalityOrder) {
      if (!requested.Has(m) || !model_->info().trained.Has(m)) continue;
      if (m == model::Modality::kStructure && !placed) continue;
      usable = usable.With(m);
    }
    if (usable.empty()) {
      return InvalidArgument("modalities {}: the graph-only model has {}{}", requested.ToString(),
                             model_->info().trained.ToString(),
                             placed ? "" : " and the scenes' objects have no positions (no S)");
    }
    return usable;
  }

  // The registration from an alignment: object-level ICP from the pose search's transform when
  // the pair verified, else the paper's fit on descriptors of the top-K matches. A verified pose
  // whose ICP the points reject is the answer too (not registered): the descriptor fit on the
  // unverified ranking is the weaker hypothesis, and on the realistic validation split it placed
  // none of the 10 such pairs among 200, at about a second each (docs/geometry.md).
  StatusOr<RegistrationResult> RegisterAligned(const SceneGraph& source,
                                               const SceneGraph& reference,
                                               const AlignResult& aligned,
                                               const RegisterOptions& options,
                                               const RegistrationConfig& config) const {
    if (aligned.verified) {
      const std::vector<ObjectMatch> pairs =
          RegistrationObjectPairs(aligned, options.align.assignment, options.align.top_k);
      const PoseFitConfig fit = PoseFitConfigFromOptions(options);
      SGALIGN_ASSIGN_OR_RETURN(
          RegistrationResult r,
          RegisterFromPose(source, reference, pairs, aligned.coarse_transform, config, fit));
      r.matches_used = MatchesUsed(aligned, pairs);
      return r;
    }
    // The paper's path on the similarity ranking: every source's top-K candidates.
    AlignResult plain;
    plain.matches = aligned.trace.similarity_matches;
    const std::vector<ObjectMatch> pairs =
        RegistrationObjectPairs(plain, AssignmentKind::kTopK, options.align.top_k);
    const std::shared_ptr<const SceneDescriptors> src_descriptors = Descriptors(source);
    const std::shared_ptr<const SceneDescriptors> ref_descriptors = Descriptors(reference);
    const DescriptorLookup lookup = [&](bool src, std::int32_t id) -> const LocalFeatures& {
      return src ? src_descriptors->Of(source, id, config.features)
                 : ref_descriptors->Of(reference, id, config.features);
    };
    SGALIGN_ASSIGN_OR_RETURN(RegistrationResult r, RegisterFromObjectDescriptors(
                                                       source, reference, pairs, lookup, config));
    r.matches_used = MatchesUsed(plain, pairs);
    r.seed = RegistrationSeed::kUnverifiedFit;
    // The same evidence as ICP's: the matched objects' points must agree under the transform
    // (top-K matches of look-alikes give a fit of many inliers on wrong objects).
    if (r.success && r.fitness < options.min_fitness) {
      r.success = false;
      r.failure_reason = fmt::format("the fit on descriptors reached fitness {:.3f} < {:.3f}",
                                     r.fitness, options.min_fitness);
      r.transform = Eigen::Matrix4f::Identity();
    }
    r.verified = false;
    return r;
  }

  // Graph-only scenes: the verified fit of the matched object centres is the answer (there are
  // no points to refine it on or to fit descriptors to).
  static RegistrationResult RegisterFromCentres(const AlignResult& aligned,
                                                const RegisterOptions& options) {
    RegistrationResult r;
    r.seed = RegistrationSeed::kObjectCentres;
    r.verified = aligned.verified;
    r.coarse_transform = aligned.coarse_transform;
    const std::vector<ObjectMatch> pairs =
        RegistrationObjectPairs(aligned, options.align.assignment, options.align.top_k);
    r.matches_used = MatchesUsed(aligned, pairs);
    r.inliers = aligned.consistent_assigned;
    r.correspondences = static_cast<int>(pairs.size());
    if (aligned.verified) {
      r.success = true;
      r.transform = aligned.coarse_transform;
    } else if (!aligned.verification_attempted) {
      r.failure_reason =
          "graph-only scenes: not every object has a position (centroid or box), so the matches "
          "could not be verified and there is no transform";
    } else {
      r.failure_reason =
          "graph-only scenes: the matched object centres did not verify" +
          (aligned.verification_failure.empty() ? std::string()
                                                : " (" + aligned.verification_failure + ")");
    }
    return r;
  }

  // The pose search of a verified first pass (pose_search.h): replaces the ranking, assignment
  // and transform when a hypothesis is feasible; keeps the first pass's overlap decision.
  struct KeyedScene {
    const SceneGraph& graph;
    std::uint64_t key;      // SceneFingerprint(graph)
    SceneSamples* samples;  // the main model's, when it sampled the scene in this call
  };
  Status Search(KeyedScene source, KeyedScene reference, const SceneFeatures& src,
                const SceneFeatures& ref, const PairSimilarity& sim,
                const VerifiedMatching& first_pass, model::Modalities modalities,
                const MatchVerificationConfig& verification, const AlignOptions& options,
                AlignResult* result) const {
    const Clock::time_point start = Clock::now();
    // The frame-aware model: the world-frame refinement model, or a world-frame main model.
    const bool own = frame_model_ == nullptr;
    const model::SgalignerModel& frame = own ? *model_ : *frame_model_;
    std::shared_ptr<const SceneFeatures> src_world;
    std::shared_ptr<const SceneFeatures> ref_world;
    if (own) {
      if (feature_options_.frame != FeatureFrame::kWorld) return Status::Ok();
    } else {
      SGALIGN_ASSIGN_OR_RETURN(src_world, Features(source.graph, source.key, frame_feature_options_,
                                                   frame_cache_, source.samples));
      SGALIGN_ASSIGN_OR_RETURN(
          ref_world, Features(reference.graph, reference.key, frame_feature_options_, frame_cache_,
                              reference.samples));
    }
    const SceneFeatures& sw = own ? src : *src_world;
    const SceneFeatures& rw = own ? ref : *ref_world;
    // Both pre-processings keep the objects with enough points, so the rows agree; a model pair
    // with other options would not, and then the first pass stands.
    if (sw.object_ids != src.object_ids || rw.object_ids != ref.object_ids) return Status::Ok();
    MatchVerificationConfig c = verification;
    c.min_similarity = options.min_similarity.value_or(DefaultMinSimilarity(frame.info().variant));
    model::EmbeddingWorkspace workspace;
    // The frame-aware model's similarities alone: mixing in the first pass's was worse on
    // validation (a weight of 0.85 for the frame-aware model: -0.0033 MRR [-0.0043, -0.0024]).
    const SimilarityUnderPose under = [&](const Eigen::Matrix4f& pose) -> StatusOr<RowMatrixXf> {
      SGALIGN_ASSIGN_OR_RETURN(const SceneFeatures moved, TransformedWorldFeatures(sw, pose));
      model::SceneEmbeddings src_emb;
      model::SceneEmbeddings ref_emb;
      // The paper-faithful model's frame: both scenes relative to the (moved) source's centre.
      SGALIGN_RETURN_IF_ERROR(frame.Embed(moved, moved.centre, modalities, &workspace, &src_emb)
                                  .WithContext("pose search, source"));
      SGALIGN_RETURN_IF_ERROR(frame.Embed(rw, moved.centre, modalities, &workspace, &ref_emb)
                                  .WithContext("pose search, reference"));
      return CosineSimilarity(src_emb.joint, ref_emb.joint);
    };
    const PoseSearchInput input{sw, rw, sim.src_ref, first_pass, c, options.shared_frame};
    SGALIGN_ASSIGN_OR_RETURN(const PoseSearchResult found, SearchPose(input, under, pose_search_));
    ApplySearch(found, sw, rw, options, c.min_similarity, result);
    result->refine_ms = MillisecondsSince(start);
    return Status::Ok();
  }

  // The scene's kept descriptors (a new, empty entry the first time).
  std::shared_ptr<const SceneDescriptors> Descriptors(const SceneGraph& scene) const {
    const std::uint64_t key = SceneFingerprint(scene);
    if (auto kept = descriptor_cache_.Find(key)) return kept;
    auto fresh = std::make_shared<const SceneDescriptors>();
    descriptor_cache_.Insert(key, fresh);
    return fresh;
  }

  // `key` = SceneFingerprint(graph). `samples` (may be null): another model's samples of the
  // scene to reuse where they were drawn alike, or filled with this build's (scene_features_
  // builder.h); untouched on a cache hit.
  StatusOr<std::shared_ptr<const SceneFeatures>> Features(const SceneGraph& graph,
                                                          std::uint64_t key,
                                                          const FeatureOptions& options,
                                                          FeatureCache& cache,
                                                          SceneSamples* samples = nullptr) const {
    if (auto cached = cache.Find(key)) return cached;
    SGALIGN_ASSIGN_OR_RETURN(SceneFeatures features,
                             BuildSceneFeatures(graph, vocabulary_, options, nullptr, samples));
    auto shared = std::make_shared<const SceneFeatures>(std::move(features));
    cache.Insert(key, shared);
    return std::shared_ptr<const SceneFeatures>(shared);
  }

  // A scene's similarity rows about `origin` and its objects' radii, kept by content, origin and
  // modalities: the invariant model's origin is always zero, so a scene is embedded once for
  // every pair it is in; a world-frame model's reference rows depend on the source's centre, so
  // they are reused only for the same source.
  StatusOr<std::shared_ptr<const EmbeddedScene>> Embedded(const SceneFeatures& features,
                                                          std::uint64_t key,
                                                          const Eigen::Vector3f& origin,
                                                          model::Modalities modalities,
                                                          const char* role) const {
    const std::uint64_t embedding_key = EmbeddingKey(key, origin, modalities.bits());
    if (auto cached = embedding_cache_.Find(embedding_key)) return cached;
    model::SceneEmbeddings emb;
    SGALIGN_RETURN_IF_ERROR(model_->Embed(features, origin, modalities, &emb).WithContext(role));
    auto shared = std::make_shared<const EmbeddedScene>(
        EmbeddedScene{MakeSimilarityRows(emb.joint), ObjectRadii(features)});
    embedding_cache_.Insert(embedding_key, shared);
    return std::shared_ptr<const EmbeddedScene>(shared);
  }

  std::unique_ptr<model::SgalignerModel> model_;
  AttributeVocabulary vocabulary_;
  FeatureOptions feature_options_;
  mutable FeatureCache cache_;
  mutable ContentCache<EmbeddedScene> embedding_cache_;  // Embedded()
  // The world-frame model of the pose search (null: none, or the main model is world-frame) and
  // its features' cache.
  std::unique_ptr<model::SgalignerModel> frame_model_;
  PoseSearchConfig pose_search_;
  FeatureOptions frame_feature_options_;
  mutable FeatureCache frame_cache_;
  // Global mosaics' per-scene screening embeddings (ScreenMosaic), by content and modalities.
  mutable ContentCache<ScreeningEmbedding> screening_cache_;
  // Registrations' per-scene object descriptors (SceneDescriptors), by content.
  mutable ContentCache<SceneDescriptors> descriptor_cache_;
};

}  // namespace

StatusOr<std::unique_ptr<AlignmentPipeline>> CreateAlignmentPipeline(const PipelineConfig& config) {
  if (config.threads_per_job < 1) {
    return InvalidArgument("threads_per_job must be at least 1, got {}", config.threads_per_job);
  }
  SGALIGN_RETURN_IF_ERROR(ValidatePoseSearchConfig(config.pose_search));
  SGALIGN_ASSIGN_OR_RETURN(AttributeVocabulary vocabulary,
                           AttributeVocabulary::Load(config.vocabulary_path));
  SGALIGN_ASSIGN_OR_RETURN(LoadedModel main, LoadModel(config.model_path, config, vocabulary));
  std::optional<LoadedModel> frame;
  if (!config.refinement_model_path.empty()) {
    if (main.features.frame != FeatureFrame::kInvariant) {
      return InvalidArgument("refinement model {}: model {} is not pose-invariant (variant '{}')",
                             config.refinement_model_path, config.model_path,
                             main.model->info().variant);
    }
    SGALIGN_ASSIGN_OR_RETURN(frame, LoadModel(config.refinement_model_path, config, vocabulary));
    if (frame->features.frame != FeatureFrame::kWorld) {
      return InvalidArgument("refinement model {} is not a world-frame model (variant '{}')",
                             config.refinement_model_path, frame->model->info().variant);
    }
    if (frame->features.num_points != main.features.num_points ||
        frame->features.min_object_points != main.features.min_object_points) {
      return FailedPrecondition(
          "refinement model {} samples {} points per object, model {} {}: their rows would "
          "differ",
          config.refinement_model_path, frame->features.num_points, config.model_path,
          main.features.num_points);
    }
  }
  return std::unique_ptr<AlignmentPipeline>(
      std::make_unique<SgalignerPipeline>(std::move(main), std::move(frame), config.pose_search,
                                          std::move(vocabulary), config.feature_cache_entries));
}

}  // namespace sgalign

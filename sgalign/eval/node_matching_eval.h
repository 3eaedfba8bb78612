// Node-matching evaluation on a benchmark split (method.md section 5, benchmark.md "Report"):
// for every graph set (GT, noise scenarios, predicted) and frame setting (same frame, moved),
// every modality combination, overall and per overlap range.
//
// The scenes go through the serving path: BuildSceneFeatures -> SgalignerModel::Embed ->
// ComputePairSimilarity, and the metrics of node_matching_metrics.h.
//
// Thread-safety: EvaluateNodeMatching() uses `threads` threads internally; the model is shared
// read-only. Errors: a split that cannot be loaded, a model/vocabulary mismatch; scenes that
// pre-processing rejects (fewer than 2 objects with enough points) are skipped and counted.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/eval/node_matching_metrics.h"
#include "sgalign/eval/verified_matching_metrics.h"
#include "sgalign/matching/match_verification.h"
#include "sgalign/model/sgaligner_model.h"
#include "sgalign/pipeline/options.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "sgalign/preprocess/scene_features_builder.h"

namespace sgalign {

enum class FrameSetting { kSameFrame, kMoved };
std::string_view FrameSettingName(FrameSetting setting);  // "same_frame" | "moved"

// Overlap ranges of the paper's per-overlap table: [10,30), [30,40), [40,50), [50,60), [60,100].
inline constexpr std::array<const char*, 5> kOverlapBins = {"10-30", "30-40", "40-50", "50-60",
                                                            "60+"};
int OverlapBin(double overlap);

// One model to evaluate, with the pre-processing it was trained with.
struct EvaluatedModel {
  std::string name;  // e.g. "sgaligner"
  const model::SgalignerModel* model = nullptr;
  const AttributeVocabulary* vocabulary = nullptr;
  FeatureOptions features;
  // Optional: the service's pipeline (the same model, and its pose search). Every pair is then
  // also aligned by AlignmentPipeline::Align, and the 'refined' entries are its answer, read
  // from the result and its trace. Null: the model's own entries only.
  const AlignmentPipeline* pipeline = nullptr;
};

struct NodeMatchingEvalConfig {
  std::string split = "test";
  std::vector<GraphSet> sets = {GraphSet::kGroundTruth};
  std::vector<FrameSetting> settings = {FrameSetting::kSameFrame, FrameSetting::kMoved};
  std::vector<model::Modalities> modality_sets;  // empty: P, P+S, P+S+R, all
  int threads = 2;
  // Verified re-ranking and assignment (match_verification.h); the defaults are the pipeline's
  // (AlignOptions). Every pair is also assigned with each kind, verified and plain, at each of
  // `assignment_thresholds` (the dustbin's min_similarity), for the comparison.
  MatchVerificationConfig verification = MatchVerificationConfigFromOptions({}).value();
  std::vector<float> assignment_thresholds = {0.3F, 0.4F, 0.5F, 0.6F, 0.7F};
  // Further consistency thresholds (metres) for the verified variants, keyed "verified_r<m>".
  std::vector<float> consistency_thresholds = {};
  // Further size factors (MatchVerificationConfig::size_factor) at the default threshold, keyed
  // "verified_f<factor>".
  std::vector<float> size_factors = {};
  // Further ranking bonuses (MatchVerificationConfig::consistency_bonus), keyed
  // "verified_b<bonus>".
  std::vector<float> consistency_bonuses = {};
  // Further inlier thresholds of the centre fit (MatchVerificationConfig::fit.inlier_threshold,
  // metres), keyed "verified_v<m>", and candidates per source node (::candidates), keyed
  // "verified_c<n>".
  std::vector<float> verify_thresholds = {};
  std::vector<int> verify_candidate_counts = {};
  // With EvaluatedModel::pipeline: the options of its Align (modalities and top_k are set per
  // cell: every reference object is ranked). In the same-frame setting the pipeline is told
  // that the scenes share a frame (AlignOptions::shared_frame) when `same_frame_shared`, as a
  // user who knows it would; the moved setting never is.
  AlignOptions align;
  bool same_frame_shared = true;
  // A diagnostic of the shared-frame rule: the moved setting's pairs are told that they share a
  // frame, which is false, so every frame the rule takes there is a wrong one
  // (NodeMatchingCell::frames_supported).
  bool moved_shared = false;
};

struct NodeMatchingCell {
  GraphSet set = GraphSet::kGroundTruth;
  FrameSetting setting = FrameSetting::kSameFrame;
  model::Modalities modalities;
  bool all_modalities = false;  // every modality the model has (key "all")
  NodeMatchingMetrics overall;
  std::array<NodeMatchingMetrics, kOverlapBins.size()> per_overlap;
  int skipped_pairs = 0;  // a scene rejected by pre-processing, or no anchor left
  // Overall only: the verified ranking, the default assignment (config.verification), and every
  // variant keyed "<verified|plain>/<top1|mutual_nn|hungarian>/<min_similarity>".
  VerifiedRankingMetrics verified;
  std::map<std::string, VerifiedRankingMetrics> verified_variants;  // "r<consistency threshold>"
  AssignmentMetrics assignment;
  std::map<std::string, AssignmentMetrics> assignment_variants;
  // With a pipeline: the ranking and assignment of its Align (the pose search's, or the first
  // pass's where it did not run or found no pose), and how many pairs the search refined.
  bool has_refined = false;
  VerifiedRankingMetrics refined;
  AssignmentMetrics refined_assignment;
  int refined_pairs = 0;
  // Pairs by the origin of the hypothesis the pose search chose (PoseHypothesisTrace::origin:
  // centre_fit, alternative, turned, shared_frame); JSON refined/chosen_origins.
  std::map<std::string, int> chosen_origins;
  // Pairs told that they share a frame whose frame hypothesis was feasible (left enough
  // consistent pairs), and those of them where the points bore it out (AlignTrace::
  // frame_supported); JSON refined/shared_frame/{feasible, supported}.
  int frames_feasible = 0;
  int frames_supported = 0;
  // Per verified pair: {first pass rotation error (deg), translation error (m), the same for
  // the pipeline's transform} against the ground truth; JSON refined/transform_errors.
  std::vector<std::array<double, 4>> transform_errors;
};

StatusOr<std::vector<NodeMatchingCell>> EvaluateNodeMatching(
    const std::filesystem::path& dataset_root, const EvaluatedModel& evaluated,
    const NodeMatchingEvalConfig& config);

// JSON of the cells: node_matching / <setting> / <set> / <modalities> / {metric: value,
// per_overlap: {bin: {...}}, verified: {mrr, hits@1..5, verified_pairs, ...}, assignment:
// {precision, recall, f1, unmatched_accuracy, ...}, assignment_variants: {<verified|plain>:
// {<kind>: {<min_similarity>: {...}}}}}; modalities spelled "P", "P+S", "P+S+R", "all" (all of
// the model's: S,R,A for the graph-only model).
nlohmann::json NodeMatchingJson(const std::vector<NodeMatchingCell>& cells);
// "all" for the model's every modality (`all`), else "P", "P+S", "S+R", ...
std::string ModalitiesKey(model::Modalities modalities, bool all);

}  // namespace sgalign

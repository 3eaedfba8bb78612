// Semantic-noise test sets (the paper's Table 3, benchmark.md) and the "predicted graph" set.
//
// Scenarios, each applied to every scene graph independently with a fraction drawn uniformly
// from 15-40% (an integer percentage, as the reference implementation draws it):
//   (i)   kRelationshipsRemoved: that fraction of the relationships removed;
//   (ii)  kObjectsRemoved: that fraction of the objects removed with their attributes and every
//         relationship that includes them (points stay in the cloud, unlabelled by the graph);
//   (iii) kRelationshipsAndObjectsRemoved: (ii) then (i), each with its own fraction;
//   (iv)  kWrongLabels: that fraction of the objects get a random other label of the catalogue
//         (a chair may become floor), class ids follow the new label, and (by default) the
//         attribute words follow it too: those an annotator gives a fresh object of the new
//         label, as a predictor that takes a chair for the floor describes a floor. With
//         labels alone the scenario changes no model input (labels are not one);
//   (v)   kWrongLabelsAndRelationships: (iv) plus that fraction of the relationships get a random
//         other predicate (never "none" or "inside").
// Counts are floor(fraction * n) for relationships and removed/relabelled objects.
//
// The predicted set imitates a scene-graph predictor: over-segmentation (a big object split in
// two instances along its longest horizontal axis), under-segmentation (a small object merged
// into what it rests on), labels confused between similar classes, attribute words dropped or
// wrong, relationships missed and spurious ones added. Segmentation changes are decided once per
// scan (so instance ids agree across the sub-scenes of a scan); label, attribute and edge noise
// per sub-scene.
//
// Thread-safety: pure functions of their inputs and the Rng.
#pragma once

#include <cstdint>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/generator/random.h"

namespace sgalign::generator {

enum class NoiseScenario {
  kRelationshipsRemoved,
  kObjectsRemoved,
  kRelationshipsAndObjectsRemoved,
  kWrongLabels,
  kWrongLabelsAndRelationships,
};
inline constexpr std::array<NoiseScenario, 5> kNoiseScenarios = {
    NoiseScenario::kRelationshipsRemoved, NoiseScenario::kObjectsRemoved,
    NoiseScenario::kRelationshipsAndObjectsRemoved, NoiseScenario::kWrongLabels,
    NoiseScenario::kWrongLabelsAndRelationships};

// Folder name of a scenario: rel_removed, obj_removed, rel_obj_removed, wrong_labels,
// wrong_labels_rels.
std::string_view NoiseScenarioName(NoiseScenario scenario);

struct NoiseParams {
  int min_percent = 15;
  int max_percent = 40;
  bool wrong_label_attributes = true;  // (iv), (v): the words follow the wrong label
};

// The graph with the scenario's noise. Object points are kept as they are (objects that stay
// keep their points); scan_cloud is not copied (noise sets reuse the ground-truth clouds).
SceneGraph ApplySemanticNoise(const SceneGraph& graph, NoiseScenario scenario,
                              const NoiseParams& params, Rng& rng);

struct PredictionParams {
  double split_probability = 0.18;    // per object with >= split_min_points points
  int split_min_points = 400;
  double merge_probability = 0.3;     // per small object resting on another
  double label_confusion = 0.18;      // per object, to a similar class
  double attribute_drop = 0.3;        // per word
  double attribute_wrong_color = 0.1; // per object
  double missed_relationships = 0.3;
  double spurious_relationships = 0.15;  // of the kept count
};

// Instance ids a predictor would give the points of one scan: per point of the scan cloud, the
// predicted instance id. Split parts get new ids above every id of the room (`first_new_id`
// upwards); merged objects take the id of their support. `supports` maps a resting object to
// what it rests on.
struct PredictedSegmentation {
  std::vector<std::int32_t> point_instance;                 // per scan point
  std::unordered_map<std::int32_t, std::int32_t> origin;    // predicted id -> ground-truth id
};
PredictedSegmentation PredictSegmentation(
    const SceneGraph& scan, const std::unordered_map<std::int32_t, std::int32_t>& supports,
    std::int32_t first_new_id, const PredictionParams& params, Rng& rng);

// The predicted graph of a sub-scene: its points relabelled by `segmentation` (the sub-scene's
// points are scan points `point_indices`), objects re-formed from the predicted instances
// (label of the ground-truth origin, possibly confused; attributes with noise), relationships
// mapped through the segmentation with misses and spurious ones. The result carries a
// scan_cloud with the predicted instance ids. Objects with fewer than min_listed_points are
// left out.
SceneGraph PredictSubsceneGraph(const SceneGraph& subscene,
                                const std::vector<std::uint32_t>& point_indices,
                                const PredictedSegmentation& segmentation,
                                const PredictionParams& params, int min_listed_points,
                                int min_relationship_points, Rng& rng);

}  // namespace sgalign::generator

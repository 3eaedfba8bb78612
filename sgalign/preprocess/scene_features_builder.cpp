#include "sgalign/preprocess/scene_features_builder.h"

#include <algorithm>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>

#include "sgalign/core/predicates.h"
#include "sgalign/preprocess/convex_hull.h"
#include "sgalign/preprocess/deterministic_random.h"
#include "sgalign/preprocess/graph_features.h"
#include "sgalign/preprocess/kept_relationships.h"

namespace sgalign {
namespace {

constexpr int kMaxSampledPoints = 1 << 16;

}  // namespace

Status ValidateFeatureOptions(const FeatureOptions& options) {
  if (options.num_points < 1 || options.num_points > kMaxSampledPoints) {
    return InvalidArgument("num_points {} is outside 1..{}", options.num_points, kMaxSampledPoints);
  }
  if (options.min_objects < 1) {
    return InvalidArgument("min_objects {} must be at least 1", options.min_objects);
  }
  return Status::Ok();
}

StatusOr<SceneFeatures> BuildSceneFeatures(const SceneGraph& graph,
                                           const AttributeVocabulary& vocab,
                                           const FeatureOptions& options, FeatureReport* report,
                                           SceneSamples* samples) {
  const std::string scene = graph.scene_id.empty() ? "<unnamed scene>" : graph.scene_id;
  auto in_scene = [&scene](const Status& s) { return s.WithContext("scene " + scene); };
  SGALIGN_RETURN_IF_ERROR(ValidateFeatureOptions(options));
  if (options.graph_only) return BuildGraphFeatures(graph, vocab, options, report);

  // Kept objects, in scene order (method.md: "drop objects with fewer than 50 points").
  FeatureReport rep;
  std::vector<const SceneObject*> kept;
  std::unordered_map<std::int32_t, std::int32_t> row_of_id;
  std::unordered_map<std::int32_t, int> seen_ids;
  kept.reserve(graph.objects.size());
  for (const SceneObject& object : graph.objects) {
    if (!seen_ids.emplace(object.id, 0).second) {
      return in_scene(InvalidArgument("duplicate object id {}", object.id));
    }
    if (object.points.size() < options.min_object_points) {
      rep.dropped_object_ids.push_back(object.id);
      continue;
    }
    row_of_id.emplace(object.id, static_cast<std::int32_t>(kept.size()));
    kept.push_back(&object);
  }
  if (kept.size() < static_cast<std::size_t>(options.min_objects)) {
    return in_scene(FailedPrecondition(
        "only {} of {} objects have at least {} points; a scene needs {} such objects", kept.size(),
        graph.objects.size(), options.min_object_points, options.min_objects));
  }

  KeptRelationshipCounts counts;
  SGALIGN_ASSIGN_OR_RETURN(const std::vector<RowRelationship> relationships,
                           [&]() -> StatusOr<std::vector<RowRelationship>> {
                             auto r = KeptRelationships(graph.relationships, row_of_id,
                                                        rep.dropped_object_ids, &counts);
                             if (!r.ok()) return in_scene(r.status());
                             return r;
                           }());

  // Another build's samples of this scene, when they were drawn alike.
  const bool reuse = samples != nullptr && samples->num_points == options.num_points &&
                     samples->seed == options.seed &&
                     samples->min_object_points == options.min_object_points &&
                     samples->objects.size() == kept.size();
  SceneSamples drawn{options.num_points, options.seed, options.min_object_points, {}};
  drawn.objects.reserve(reuse ? 0 : kept.size());

  const auto num_objects = static_cast<std::int32_t>(kept.size());
  const auto num_points = static_cast<Eigen::Index>(options.num_points);
  SceneFeatures f;
  f.scene_id = graph.scene_id;
  f.num_points = options.num_points;
  f.frame = options.frame;
  f.object_ids.reserve(kept.size());
  f.points.resize(num_objects * num_points, 3);
  f.attributes = RowMatrixXf::Zero(num_objects, vocab.size());

  std::vector<Eigen::Vector3f> barycentres(kept.size());
  std::vector<Eigen::Vector3f> means(kept.size());  // mean of each object's points
  Eigen::Vector3d point_sum = Eigen::Vector3d::Zero();
  std::size_t point_count = 0;
  float floor_z = std::numeric_limits<float>::infinity();
  for (std::int32_t row = 0; row < num_objects; ++row) {
    const SceneObject& object = *kept[static_cast<std::size_t>(row)];
    f.object_ids.push_back(object.id);
    const std::span<const Eigen::Vector3f> xyz(object.points.xyz);

    if (options.frame == FeatureFrame::kWorld) {
      // Only the world frame's structure feature uses the barycentre; the invariant frame's
      // are built from the means (InvariantStructureFeatures), so it skips the hull.
      auto hull = ConvexHullBarycentre(xyz);
      if (!hull.ok()) {
        return in_scene(hull.status().WithContext(fmt::format("object {}", object.id)));
      }
      barycentres[static_cast<std::size_t>(row)] = hull->barycentre;
      if (hull->shape != HullShape::kPolyhedron) ++rep.degenerate_hulls;
    } else if (const auto bad = std::find_if(
                   xyz.begin(), xyz.end(), [](const Eigen::Vector3f& p) { return !p.allFinite(); });
               bad != xyz.end()) {
      return in_scene(InvalidArgument("object {}: point {} has a non-finite coordinate", object.id,
                                      bad - xyz.begin()));
    }

    if (!reuse) {
      auto sampled = FarthestPointSample(
          xyz, options.num_points, ObjectSamplingSeed(options.seed, graph.scene_id, object.id));
      if (!sampled.ok()) {
        return in_scene(sampled.status().WithContext(fmt::format("object {}", object.id)));
      }
      drawn.objects.push_back(std::move(sampled).value());
    }
    const std::vector<std::int32_t>& indices =
        reuse ? samples->objects[static_cast<std::size_t>(row)] : drawn.objects.back();
    const Eigen::Index base = row * num_points;
    for (Eigen::Index k = 0; k < num_points; ++k) {
      f.points.row(base + k) =
          xyz[static_cast<std::size_t>(indices[static_cast<std::size_t>(k)])].transpose();
    }
    Eigen::Vector3d object_sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : xyz) {
      object_sum += p.cast<double>();
      floor_z = std::min(floor_z, p.z());
    }
    point_sum += object_sum;
    point_count += xyz.size();
    const Eigen::Vector3f mean = (object_sum / static_cast<double>(xyz.size())).cast<float>();
    means[static_cast<std::size_t>(row)] = mean;
    // The radius before the samples may move into the object's own frame, which keeps their
    // distances from the object's centre but not from its centre in the scene.
    float radius = 0.F;
    for (Eigen::Index k = 0; k < num_points; ++k)
      radius = std::max(radius, (f.points.row(base + k).transpose() - mean).norm());
    f.object_radii.push_back(radius);
    if (options.frame == FeatureFrame::kInvariant) {
      ToCanonicalFrame(ObjectCanonicalFrame(xyz), &f.points, base, num_points);
    }

    rep.unknown_attribute_words += vocab.Encode(
        object.attributes,
        std::span<float>(f.attributes.row(row).data(), static_cast<std::size_t>(vocab.size())));
  }
  f.centre = (point_sum / static_cast<double>(point_count)).cast<float>();

  f.relationships = RelationshipHistogram(relationships, num_objects, options.histogram);
  const std::int32_t root = RootObjectRow(relationships, f.object_ids);
  if (options.frame == FeatureFrame::kInvariant) {
    f.centre.setZero();  // the samples are already object-local
    f.structure = InvariantStructureFeatures(means, relationships, floor_z);
  } else {
    f.structure = StructureFeatures(barycentres, root);
  }
  f.object_centres.resize(num_objects, 3);
  for (std::int32_t row = 0; row < num_objects; ++row) {
    f.object_centres.row(row) = means[static_cast<std::size_t>(row)].transpose();
  }
  f.edges = StructureGraphEdges(relationships, num_objects, options.structure_edges);

  rep.root_object_id = f.object_ids[static_cast<std::size_t>(root)];
  rep.relationships_kept = counts.kept;
  rep.relationships_duplicate = counts.duplicates;
  rep.relationships_dropped = counts.dropped_ends;
  if (report != nullptr) *report = std::move(rep);
  if (samples != nullptr && !reuse) *samples = std::move(drawn);
  return f;
}

StatusOr<SceneFeatures> TransformedWorldFeatures(const SceneFeatures& features,
                                                 const Eigen::Matrix4f& transform) {
  if (features.frame != FeatureFrame::kWorld) {
    return InvalidArgument("features of scene {} are not in the world frame; they do not move",
                           features.scene_id);
  }
  const Eigen::Matrix3f r = transform.topLeftCorner<3, 3>();
  const Eigen::RowVector3f t = transform.topRightCorner<3, 1>().transpose();
  SceneFeatures moved = features;
  // Row vectors: p' = p R^T + t.
  moved.points = (features.points * r.transpose()).rowwise() + t;
  moved.centre = r * features.centre + t.transpose();
  moved.structure = features.structure * r.transpose();  // differences of centres turn only
  if (features.object_centres.rows() > 0) {
    moved.object_centres = (features.object_centres * r.transpose()).rowwise() + t;
  }
  return moved;
}

}  // namespace sgalign

#include "sgalign/preprocess/graph_features.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <unordered_map>
#include <vector>

#include "sgalign/preprocess/kept_relationships.h"

namespace sgalign {
namespace {

struct Placement {
  std::optional<Eigen::Vector3f> position;
  float bottom = 0.F;
  float radius = 0.F;
};

Placement PlacementOf(const SceneObject& o) {
  Placement p;
  p.position = ObjectPosition(o);
  if (!p.position) return p;
  if (!o.points.empty()) {
    p.bottom = std::numeric_limits<float>::infinity();
    for (const Eigen::Vector3f& x : o.points.xyz) {
      p.bottom = std::min(p.bottom, x.z());
      p.radius = std::max(p.radius, (x - *p.position).norm());
    }
  } else if (o.box) {
    // The lowest corner: centre.z minus the half extents projected on z.
    const Eigen::Vector3f half = 0.5F * o.box->size;
    p.bottom = o.box->centre.z() - o.box->rotation.row(2).cwiseAbs().transpose().dot(half);
    p.radius = half.norm();
  } else {
    p.bottom = p.position->z();
  }
  return p;
}

}  // namespace

StatusOr<SceneFeatures> BuildGraphFeatures(const SceneGraph& graph,
                                           const AttributeVocabulary& vocab,
                                           const FeatureOptions& options, FeatureReport* report) {
  const std::string scene = graph.scene_id.empty() ? "<unnamed scene>" : graph.scene_id;
  const auto in_scene = [&scene](const Status& s) { return s.WithContext("scene " + scene); };
  SGALIGN_RETURN_IF_ERROR(ValidateFeatureOptions(options));
  const auto n = static_cast<std::int32_t>(graph.objects.size());
  if (n < options.min_objects) {
    return in_scene(FailedPrecondition("{} objects; a scene needs {}", n, options.min_objects));
  }
  std::unordered_map<std::int32_t, std::int32_t> row_of_id;
  for (std::int32_t row = 0; row < n; ++row) {
    if (!row_of_id.emplace(graph.objects[static_cast<std::size_t>(row)].id, row).second) {
      return in_scene(InvalidArgument("duplicate object id {}",
                                      graph.objects[static_cast<std::size_t>(row)].id));
    }
  }
  FeatureReport rep;
  KeptRelationshipCounts counts;
  auto kept = KeptRelationships(graph.relationships, row_of_id, {}, &counts);
  if (!kept.ok()) return in_scene(kept.status());
  const std::vector<RowRelationship>& relationships = *kept;

  SceneFeatures f;
  f.scene_id = graph.scene_id;
  f.num_points = 1;
  f.frame = options.frame;
  f.points = RowPoints::Zero(n, 3);
  f.attributes = RowMatrixXf::Zero(n, vocab.size());
  f.object_radii.assign(static_cast<std::size_t>(n), 0.F);
  std::vector<Eigen::Vector3f> positions(static_cast<std::size_t>(n), Eigen::Vector3f::Zero());
  bool placed = true;
  float floor_z = std::numeric_limits<float>::infinity();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::int32_t row = 0; row < n; ++row) {
    const SceneObject& o = graph.objects[static_cast<std::size_t>(row)];
    f.object_ids.push_back(o.id);
    const Placement p = PlacementOf(o);
    if (p.position) {
      positions[static_cast<std::size_t>(row)] = *p.position;
      f.points.row(row) = p.position->transpose();
      f.object_radii[static_cast<std::size_t>(row)] = p.radius;
      floor_z = std::min(floor_z, p.bottom);
      sum += p.position->cast<double>();
    } else {
      placed = false;
    }
    rep.unknown_attribute_words += vocab.Encode(
        o.attributes,
        std::span<float>(f.attributes.row(row).data(), static_cast<std::size_t>(vocab.size())));
  }
  f.relationships = RelationshipHistogram(relationships, n, options.histogram);
  const std::int32_t root = RootObjectRow(relationships, f.object_ids);
  f.edges = StructureGraphEdges(relationships, n, options.structure_edges);
  if (placed) {
    f.object_centres.resize(n, 3);
    for (std::int32_t row = 0; row < n; ++row) {
      f.object_centres.row(row) = positions[static_cast<std::size_t>(row)].transpose();
    }
    if (options.frame == FeatureFrame::kInvariant) {
      f.structure = InvariantStructureFeatures(positions, relationships, floor_z);
    } else {
      f.structure = StructureFeatures(positions, root);
      f.centre = (sum / static_cast<double>(n)).cast<float>();
    }
  } else {
    f.structure = RowPoints::Zero(n, 3);
    f.object_radii.clear();
  }
  rep.root_object_id = f.object_ids[static_cast<std::size_t>(root)];
  rep.relationships_kept = counts.kept;
  rep.relationships_duplicate = counts.duplicates;
  rep.relationships_dropped = counts.dropped_ends;
  if (report != nullptr) *report = std::move(rep);
  return f;
}

}  // namespace sgalign

#include "sgalign/core/validation.h"

#include <cmath>
#include <unordered_set>

#include <Eigen/LU>

#include "sgalign/core/predicates.h"

namespace sgalign {
namespace {

Status ValidateCloud(const PointCloud& cloud, const ValidationLimits& limits,
                     const std::string& where) {
  if (cloud.has_color() && cloud.rgb.size() != cloud.xyz.size()) {
    return InvalidArgument("{}: {} colours for {} points", where, cloud.rgb.size(),
                           cloud.xyz.size());
  }
  for (std::size_t i = 0; i < cloud.xyz.size(); ++i) {
    const Eigen::Vector3f& p = cloud.xyz[i];
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(p[k])) {
        return InvalidArgument("{}: point {} has a non-finite coordinate ({}, {}, {})", where, i,
                               p.x(), p.y(), p.z());
      }
      if (std::abs(p[k]) > limits.max_abs_coordinate) {
        return InvalidArgument("{}: point {} coordinate {} exceeds {} m", where, i, p[k],
                               limits.max_abs_coordinate);
      }
    }
  }
  return Status::Ok();
}

// A graph-only object's centroid and box: finite, within the coordinate limit, sizes >= 0, the
// rotation orthonormal with determinant +1 (to 1e-3).
Status ValidatePlacement(const SceneObject& o, const ValidationLimits& limits,
                         const std::string& where) {
  const auto inside = [&](const Eigen::Vector3f& v) {
    return v.allFinite() && v.cwiseAbs().maxCoeff() <= limits.max_abs_coordinate;
  };
  if (o.centroid && !inside(*o.centroid)) {
    return InvalidArgument("{}: centroid is not finite or beyond {} m", where,
                           limits.max_abs_coordinate);
  }
  if (!o.box) return Status::Ok();
  const ObjectBox& b = *o.box;
  if (!inside(b.centre)) {
    return InvalidArgument("{}: box centre is not finite or beyond {} m", where,
                           limits.max_abs_coordinate);
  }
  if (!inside(b.size) || b.size.minCoeff() < 0.F) {
    return InvalidArgument("{}: box size must be finite and >= 0", where);
  }
  const Eigen::Matrix3f& r = b.rotation;
  if (!r.allFinite() || !(r.transpose() * r).isIdentity(1e-3F) ||
      std::abs(r.determinant() - 1.F) > 1e-3F) {
    return InvalidArgument("{}: box rotation is not a rotation (orthonormal, determinant +1)",
                           where);
  }
  return Status::Ok();
}

}  // namespace

Status ValidateSceneGraph(const SceneGraph& graph, const ValidationLimits& limits) {
  const std::string scene = graph.scene_id.empty() ? "<unnamed scene>" : graph.scene_id;
  auto fail = [&scene](const Status& s) { return s.WithContext("scene " + scene); };

  if (graph.objects.empty() && !limits.allow_empty) {
    return fail(InvalidArgument("scene graph has no objects"));
  }
  if (graph.objects.size() > limits.max_objects) {
    return fail(ResourceExhausted("{} objects exceed the limit of {}", graph.objects.size(),
                                  limits.max_objects));
  }
  if (graph.relationships.size() > limits.max_relationships) {
    return fail(ResourceExhausted("{} relationships exceed the limit of {}",
                                  graph.relationships.size(), limits.max_relationships));
  }

  std::unordered_set<std::int32_t> ids;
  ids.reserve(graph.objects.size());
  std::size_t total_points = 0;
  for (const SceneObject& o : graph.objects) {
    const std::string where = "object " + std::to_string(o.id);
    if (!ids.insert(o.id).second) return fail(InvalidArgument("duplicate object id {}", o.id));
    if (o.label.size() > limits.max_label_length) {
      return fail(InvalidArgument("{}: label of {} bytes exceeds {}", where, o.label.size(),
                                  limits.max_label_length));
    }
    std::size_t words = 0;
    for (const auto& [kind, list] : o.attributes) words += list.size();
    if (words > limits.max_attribute_words) {
      return fail(ResourceExhausted("{}: {} attribute words exceed {}", where, words,
                                    limits.max_attribute_words));
    }
    if (limits.require_points && o.points.empty()) {
      return fail(InvalidArgument("{} ({}) has no points", where, o.label));
    }
    if (o.points.size() > limits.max_points_per_object) {
      return fail(ResourceExhausted("{}: {} points exceed the per-object limit of {}", where,
                                    o.points.size(), limits.max_points_per_object));
    }
    total_points += o.points.size();
    SGALIGN_RETURN_IF_ERROR(fail(ValidateCloud(o.points, limits, where)));
    SGALIGN_RETURN_IF_ERROR(fail(ValidatePlacement(o, limits, where)));
  }

  if (graph.scan_cloud) {
    const ScanCloud& scan = *graph.scan_cloud;
    total_points += scan.points.size();
    if (!scan.object_ids.empty() && scan.object_ids.size() != scan.points.size()) {
      return fail(InvalidArgument("scan cloud: {} instance ids for {} points",
                                  scan.object_ids.size(), scan.points.size()));
    }
    SGALIGN_RETURN_IF_ERROR(fail(ValidateCloud(scan.points, limits, "scan cloud")));
  }
  if (total_points > limits.max_total_points) {
    return fail(ResourceExhausted("{} points in total exceed the limit of {}", total_points,
                                  limits.max_total_points));
  }

  for (std::size_t i = 0; i < graph.relationships.size(); ++i) {
    const Relationship& r = graph.relationships[i];
    const std::string where = "relationship " + std::to_string(i);
    if (!IsValidPredicate(r.predicate)) {
      return fail(InvalidArgument("{}: unknown predicate index {} (valid: 0..{})", where,
                                  r.predicate, kNumPredicates - 1));
    }
    if (!ids.contains(r.subject_id)) {
      return fail(
          InvalidArgument("{}: subject {} is not an object of the scene", where, r.subject_id));
    }
    if (!ids.contains(r.object_id)) {
      return fail(
          InvalidArgument("{}: object {} is not an object of the scene", where, r.object_id));
    }
  }
  return Status::Ok();
}

}  // namespace sgalign

#include "sgalign/pipeline/change_detection.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <unordered_map>
#include <utility>

#include "sgalign/geometry/object_icp.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/voxel_downsample.h"
#include "sgalign/matching/assignment.h"

namespace sgalign {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// At most this many query points an object (walls and floors hold thousands).
constexpr std::size_t kMaxQueryPoints = 400;
// Step a's refinement only polishes a pose that already agrees: short correspondences.
const ObjectIcpConfig kInPlaceIcp{{0.1F, 0.05F, 0.03F}, 10, 0.05F};
// Step b's starts are the centres put on each other: the default coarse-to-fine list and a
// finer last stage.
const ObjectIcpConfig kMovedIcp{{0.4F, 0.15F, 0.06F, 0.03F}, 10, 0.05F};

// Fits of one pair whose agreement is within this of the best are equally good.
constexpr float kSymmetryTolerance = 0.03F;

// The rescan's transform refined on the objects in place: the registration's residual error
// moves every object alike, where a moved object moves alone.
const ObjectIcpConfig kRefineIcp{{0.2F, 0.1F, 0.05F, 0.03F}, 10, 0.05F};
constexpr std::size_t kMinRefinePairs = 3;

// One object, in the reference frame (a rescan object already moved by T).
struct PlacedObject {
  const SceneObject* object = nullptr;
  std::vector<Eigen::Vector3f> query;        // voxel-downsampled, at most kMaxQueryPoints
  std::shared_ptr<const ObjectCloud> cloud;  // finer subsample with the full cloud's normals
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // mean of the points
  Eigen::Vector3f lo = Eigen::Vector3f::Zero();      // axis-aligned bounds
  Eigen::Vector3f hi = Eigen::Vector3f::Zero();
  bool has_points() const { return cloud != nullptr; }
  float diagonal() const { return (hi - lo).norm(); }
};

PlacedObject Place(const SceneObject& object, const Eigen::Matrix4f& transform, float voxel) {
  PlacedObject out;
  out.object = &object;
  if (object.points.empty()) return out;
  std::vector<Eigen::Vector3f> points = TransformPoints(transform, object.points.xyz);
  out.centre = Centroid(points);
  out.lo = points.front();
  out.hi = points.front();
  for (const Eigen::Vector3f& p : points) {
    out.lo = out.lo.cwiseMin(p);
    out.hi = out.hi.cwiseMax(p);
  }
  out.query = SpreadSubsample(VoxelDownsample(points, voxel), kMaxQueryPoints);
  std::vector<Eigen::Vector3f> fine = VoxelDownsample(points, 0.5F * voxel);
  if (out.query.empty() || fine.empty()) return out;  // nothing finite
  out.cloud = std::make_shared<const ObjectCloud>(std::move(fine), points);
  return out;
}

// min of both directions' PointAgreement with `a` moved by `motion` (reference frame) onto `b`.
float Agreement(const PlacedObject& a, const PlacedObject& b, const Eigen::Matrix4f& motion,
                float tau) {
  const float forward = PointAgreement(a.query, b.cloud->tree(), motion, tau);
  if (forward <= 0.F) return 0.F;
  const float backward =
      PointAgreement(b.query, a.cloud->tree(), InverseRigidTransform(motion), tau);
  return std::min(forward, backward);
}

bool BoundsTouch(const PlacedObject& a, const PlacedObject& b, float margin) {
  for (int k = 0; k < 3; ++k) {
    if (a.lo[k] > b.hi[k] + margin || b.lo[k] > a.hi[k] + margin) return false;
  }
  return true;
}

// A rescan object's pose fitted onto a reference object: refine `initial` (rescan object ->
// reference object, reference frame) and score it.
struct Fit {
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  float agreement = 0.F;
};
Fit FitObject(const PlacedObject& rescan, const PlacedObject& reference,
              std::span<const Eigen::Matrix4f> starts, const ObjectIcpConfig& icp, float tau) {
  std::vector<MatchedObjectSet::SharedPair> pairs(1);
  pairs[0].source = rescan.query;
  pairs[0].reference = reference.cloud;
  const MatchedObjectSet set(std::move(pairs));
  std::vector<Fit> fits;
  float best = -1.F;
  for (const Eigen::Matrix4f& start : starts) {
    const Eigen::Matrix4f t = RefineObjectIcp(set, start, icp);
    fits.push_back({t, Agreement(rescan, reference, t, tau)});
    best = std::max(best, fits.back().agreement);
  }
  // A symmetric object fits as well turned by a half or a quarter turn: of the fits about as
  // good as the best, the smallest turn (objects are more often turned a little than a lot).
  Fit chosen;
  double chosen_turn = 1e9;
  for (const Fit& f : fits) {
    if (f.agreement < best - kSymmetryTolerance) continue;
    const double turn = RotationAngleDeg(f.transform.topLeftCorner<3, 3>().cast<double>());
    if (turn < chosen_turn) {
      chosen = f;
      chosen_turn = turn;
    }
  }
  return chosen;
}

void SetMotion(const Fit& fit, const PlacedObject& reference, ObjectChange* change) {
  // The fit maps the rescan object onto the reference object; the object's motion is its inverse.
  change->motion = InverseRigidTransform(fit.transform);
  change->motion_translation =
      (TransformPoint(change->motion, reference.centre) - reference.centre).norm();
  change->motion_rotation_deg =
      static_cast<float>(RotationAngleDeg(change->motion.topLeftCorner<3, 3>().cast<double>()));
  change->agreement = fit.agreement;
}

constexpr float kNotAllowed = -std::numeric_limits<float>::infinity();

}  // namespace

std::string_view ChangeClassName(ChangeClass c) {
  switch (c) {
    case ChangeClass::kUnchanged:
      return "unchanged";
    case ChangeClass::kMoved:
      return "moved";
    case ChangeClass::kRemoved:
      return "removed";
    case ChangeClass::kAdded:
      return "added";
    case ChangeClass::kRelabelled:
      return "relabelled";
  }
  return "unchanged";
}

int ChangeCounts::Of(ChangeClass c) const {
  switch (c) {
    case ChangeClass::kUnchanged:
      return unchanged;
    case ChangeClass::kMoved:
      return moved;
    case ChangeClass::kRemoved:
      return removed;
    case ChangeClass::kAdded:
      return added;
    case ChangeClass::kRelabelled:
      return relabelled;
  }
  return 0;
}

Status ValidateChangeDetectionConfig(const ChangeDetectionConfig& c) {
  const auto in = [](float v, float lo, float hi) {
    return std::isfinite(v) && v >= lo && v <= hi;
  };
  if (!in(c.agreement_tau, 1e-4F, 1.F)) {
    return InvalidArgument("agreement_tau {} is out of range (0, 1] m", c.agreement_tau);
  }
  if (!in(c.in_place_min_agreement, 1e-6F, 1.F)) {
    return InvalidArgument("in_place_min_agreement {} is out of range (0, 1]",
                           c.in_place_min_agreement);
  }
  if (!in(c.moved_min_gain, 0.F, 1.F)) {
    return InvalidArgument("moved_min_gain {} is out of range 0..1", c.moved_min_gain);
  }
  if (!in(c.min_motion_translation, 0.F, 100.F)) {
    return InvalidArgument("min_motion_translation {} is out of range 0..100 m",
                           c.min_motion_translation);
  }
  if (!in(c.min_motion_rotation_deg, 0.F, 180.F)) {
    return InvalidArgument("min_motion_rotation_deg {} is out of range 0..180",
                           c.min_motion_rotation_deg);
  }
  if (!in(c.moved_min_agreement, 1e-6F, 1.F)) {
    return InvalidArgument("moved_min_agreement {} is out of range (0, 1]", c.moved_min_agreement);
  }
  if (!in(c.moved_min_similarity, -1.F, 1.F)) {
    return InvalidArgument("moved_min_similarity {} is out of range -1..1", c.moved_min_similarity);
  }
  if (!in(c.max_motion, 1e-3F, 1000.F)) {
    return InvalidArgument("max_motion {} is out of range (0, 1000] m", c.max_motion);
  }
  if (!in(c.max_size_ratio, 1.F, 1000.F)) {
    return InvalidArgument("max_size_ratio {} is out of range 1..1000", c.max_size_ratio);
  }
  if (c.yaw_starts < 1 || c.yaw_starts > 36) {
    return InvalidArgument("yaw_starts {} is out of range 1..36", c.yaw_starts);
  }
  if (c.refine_rounds < 0 || c.refine_rounds > 5) {
    return InvalidArgument("refine_rounds {} is out of range 0..5", c.refine_rounds);
  }
  if (!in(c.voxel_size, 0.F, 1.F)) {
    return InvalidArgument("voxel_size {} is out of range 0..1 m", c.voxel_size);
  }
  return Status::Ok();
}

StatusOr<ChangeDetectionResult> ClassifyObjectChanges(const SceneGraph& reference,
                                                      const SceneGraph& rescan,
                                                      const Eigen::Matrix4f& rescan_to_reference,
                                                      const ObjectSimilarity& similarity,
                                                      const ChangeDetectionConfig& config) {
  SGALIGN_RETURN_IF_ERROR(ValidateChangeDetectionConfig(config));
  if (!rescan_to_reference.allFinite()) {
    return InvalidArgument("the rescan -> reference transform is not finite");
  }
  for (const SceneGraph* scene : {&reference, &rescan}) {
    if (scene->IsGraphOnly()) {
      return FailedPrecondition(
          "scene '{}' is a graph only (no object has points): change detection compares the "
          "objects' points",
          scene->scene_id);
    }
  }
  const Clock::time_point start = Clock::now();
  const float tau = config.agreement_tau;
  std::vector<PlacedObject> ref;
  std::vector<PlacedObject> res;
  ref.reserve(reference.objects.size());
  res.reserve(rescan.objects.size());
  for (const SceneObject& o : reference.objects) {
    ref.push_back(Place(o, Eigen::Matrix4f::Identity(), config.voxel_size));
  }
  const int n_res = static_cast<int>(rescan.objects.size());
  const int n_ref = static_cast<int>(ref.size());
  const auto at = [](auto& v, int i) -> auto& { return v[static_cast<std::size_t>(i)]; };

  // Per reference object its change (index into ref), per rescan object whether it is matched.
  std::vector<std::optional<ObjectChange>> ref_change(ref.size());
  std::vector<char> res_matched(rescan.objects.size(), 0);
  const auto pair_change = [&](int i, int j) {
    ObjectChange c;
    c.reference_id = at(ref, j).object->id;
    c.rescan_id = at(res, i).object->id;
    c.reference_label = at(ref, j).object->label;
    c.rescan_label = at(res, i).object->label;
    if (similarity) c.similarity = similarity(*c.rescan_id, *c.reference_id).value_or(0.F);
    return c;
  };

  // a. In place, with the transform refined on the objects in place.
  Eigen::Matrix4f transform = rescan_to_reference;
  std::vector<AssignedPair> in_place_pairs;
  for (int round = 0;; ++round) {
    res.clear();
    for (const SceneObject& o : rescan.objects) {
      res.push_back(Place(o, transform, config.voxel_size));
    }
    RowMatrixXf in_place = RowMatrixXf::Constant(n_res, n_ref, kNotAllowed);
    for (int i = 0; i < n_res; ++i) {
      if (!at(res, i).has_points()) continue;
      for (int j = 0; j < n_ref; ++j) {
        if (!at(ref, j).has_points() || !BoundsTouch(at(res, i), at(ref, j), tau)) continue;
        const float g = Agreement(at(res, i), at(ref, j), Eigen::Matrix4f::Identity(), tau);
        if (g >= config.in_place_min_agreement) in_place(i, j) = g;
      }
    }
    in_place_pairs = HungarianAssignment(in_place, 0.F);
    if (round >= config.refine_rounds || in_place_pairs.size() < kMinRefinePairs) break;
    std::vector<MatchedObjectSet::SharedPair> pairs;
    for (const AssignedPair& p : in_place_pairs) {
      pairs.push_back({at(res, p.src_row).query, at(ref, p.ref_row).cloud, 1.F});
    }
    const MatchedObjectSet set(std::move(pairs));
    transform = RefineObjectIcp(set, Eigen::Matrix4f::Identity(), kRefineIcp) * transform;
  }
  for (const AssignedPair& p : in_place_pairs) {
    const PlacedObject& s = at(res, p.src_row);
    const PlacedObject& r = at(ref, p.ref_row);
    ObjectChange c = pair_change(p.src_row, p.ref_row);
    const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
    const Fit fit = FitObject(s, r, std::span(&identity, 1), kInPlaceIcp, tau);
    ObjectChange moved = c;
    SetMotion(fit, r, &moved);
    const bool shifted = moved.motion_translation >= config.min_motion_translation ||
                         moved.motion_rotation_deg >= config.min_motion_rotation_deg;
    if (fit.agreement - p.score >= config.moved_min_gain && shifted) {
      moved.change = ChangeClass::kMoved;
      c = moved;
    } else {
      c.change =
          c.reference_label == c.rescan_label ? ChangeClass::kUnchanged : ChangeClass::kRelabelled;
      c.agreement = p.score;
    }
    at(ref_change, p.ref_row) = c;
    at(res_matched, p.src_row) = 1;
  }

  // b. Moved: the objects left over.
  std::vector<int> free_res;
  std::vector<int> free_ref;
  for (int i = 0; i < n_res; ++i) {
    if (!at(res_matched, i) && at(res, i).has_points()) free_res.push_back(i);
  }
  for (int j = 0; j < n_ref; ++j) {
    if (!at(ref_change, j) && at(ref, j).has_points()) free_ref.push_back(j);
  }
  const int n_free_res = static_cast<int>(free_res.size());
  const int n_free_ref = static_cast<int>(free_ref.size());
  RowMatrixXf moved_scores = RowMatrixXf::Constant(n_free_res, n_free_ref, kNotAllowed);
  std::vector<Fit> fits(free_res.size() * free_ref.size());
  std::vector<Eigen::Matrix4f> starts(static_cast<std::size_t>(config.yaw_starts));
  for (int a = 0; a < n_free_res; ++a) {
    const PlacedObject& s = at(res, at(free_res, a));
    for (int b = 0; b < n_free_ref; ++b) {
      const PlacedObject& r = at(ref, at(free_ref, b));
      if ((s.centre - r.centre).norm() > config.max_motion) continue;
      const float ds = std::max(s.diagonal(), 1e-3F);
      const float dr = std::max(r.diagonal(), 1e-3F);
      if (std::max(ds, dr) / std::min(ds, dr) > config.max_size_ratio) continue;
      if (s.object->label != r.object->label) {
        const std::optional<float> sim =
            similarity ? similarity(s.object->id, r.object->id) : std::nullopt;
        if (!sim || *sim < config.moved_min_similarity) continue;
      }
      for (int k = 0; k < config.yaw_starts; ++k) {
        const float yaw = 2.F * std::numbers::pi_v<float> * static_cast<float>(k) /
                          static_cast<float>(config.yaw_starts);
        // Turn about the rescan object's centre, then put that centre on the reference's.
        at(starts, k) =
            YawTranslationTransform(yaw, r.centre) * YawTranslationTransform(0.F, -s.centre);
      }
      const Fit fit = FitObject(s, r, starts, kMovedIcp, tau);
      at(fits, a * n_free_ref + b) = fit;
      if (fit.agreement >= config.moved_min_agreement) moved_scores(a, b) = fit.agreement;
    }
  }
  for (const AssignedPair& p : HungarianAssignment(moved_scores, 0.F)) {
    const int i = at(free_res, p.src_row);
    const int j = at(free_ref, p.ref_row);
    ObjectChange c = pair_change(i, j);
    c.change = ChangeClass::kMoved;
    SetMotion(at(fits, p.src_row * n_free_ref + p.ref_row), at(ref, j), &c);
    at(ref_change, j) = c;
    at(res_matched, i) = 1;
  }

  // c. What is left; the result in the documented order.
  ChangeDetectionResult result;
  for (int j = 0; j < n_ref; ++j) {
    if (!at(ref_change, j)) {
      ObjectChange c;
      c.change = ChangeClass::kRemoved;
      c.reference_id = at(ref, j).object->id;
      c.reference_label = at(ref, j).object->label;
      at(ref_change, j) = c;
    }
    result.objects.push_back(*at(ref_change, j));
  }
  std::vector<ObjectChange> added;
  for (int i = 0; i < n_res; ++i) {
    if (at(res_matched, i)) continue;
    ObjectChange c;
    c.change = ChangeClass::kAdded;
    c.rescan_id = at(res, i).object->id;
    c.rescan_label = at(res, i).object->label;
    added.push_back(std::move(c));
  }
  const auto by_id = [](const ObjectChange& a, const ObjectChange& b) {
    return a.reference_id.value_or(a.rescan_id.value_or(0)) <
           b.reference_id.value_or(b.rescan_id.value_or(0));
  };
  std::stable_sort(result.objects.begin(), result.objects.end(), by_id);
  std::stable_sort(added.begin(), added.end(), by_id);
  result.objects.insert(result.objects.end(), added.begin(), added.end());
  for (const ObjectChange& c : result.objects) {
    switch (c.change) {
      case ChangeClass::kUnchanged:
        ++result.counts.unchanged;
        break;
      case ChangeClass::kMoved:
        ++result.counts.moved;
        break;
      case ChangeClass::kRemoved:
        ++result.counts.removed;
        break;
      case ChangeClass::kAdded:
        ++result.counts.added;
        break;
      case ChangeClass::kRelabelled:
        ++result.counts.relabelled;
        break;
    }
  }
  result.registered = true;
  result.transform = transform;
  result.classify_ms = MillisecondsSince(start);
  return result;
}

std::int64_t SimilarityKey(std::int32_t rescan_id, std::int32_t reference_id) {
  return (static_cast<std::int64_t>(rescan_id) << 32) ^ static_cast<std::uint32_t>(reference_id);
}

std::optional<float> RescanAlignment::Similarity(std::int32_t rescan_id,
                                                 std::int32_t reference_id) const {
  const auto it = similarities.find(SimilarityKey(rescan_id, reference_id));
  if (it == similarities.end()) return std::nullopt;
  return it->second;
}

StatusOr<RescanAlignment> AlignRescan(const AlignmentPipeline& pipeline,
                                      const SceneGraph& reference, const SceneGraph& rescan,
                                      const RegisterOptions& options) {
  for (const SceneGraph* scene : {&reference, &rescan}) {
    if (scene->objects.empty()) {
      return InvalidArgument("scene '{}' has no objects", scene->scene_id);
    }
  }
  const Clock::time_point start = Clock::now();
  RescanAlignment out;
  SGALIGN_ASSIGN_OR_RETURN(out.registration, pipeline.Register(rescan, reference, options));
  // The model's similarity of every pair it ranks: the plain ranking of a wide top-K.
  AlignOptions wide = options.align;
  wide.top_k = std::max(wide.top_k, 50);
  wide.refine = false;
  SGALIGN_ASSIGN_OR_RETURN(const AlignResult aligned, pipeline.Align(rescan, reference, wide));
  for (const NodeMatch& m : aligned.trace.similarity_matches) {
    for (const MatchCandidate& c : m.candidates) {
      out.similarities[SimilarityKey(m.src_id, c.ref_id)] = c.score;
    }
  }
  out.elapsed_ms = MillisecondsSince(start);
  return out;
}

StatusOr<ChangeDetectionResult> ClassifyAlignedRescan(const SceneGraph& reference,
                                                      const SceneGraph& rescan,
                                                      const RescanAlignment& alignment,
                                                      const ChangeDetectionConfig& config) {
  SGALIGN_RETURN_IF_ERROR(ValidateChangeDetectionConfig(config));
  ChangeDetectionResult result;
  if (alignment.registration.success) {
    const ObjectSimilarity similarity = [&](std::int32_t s, std::int32_t r) {
      return alignment.Similarity(s, r);
    };
    SGALIGN_ASSIGN_OR_RETURN(
        result, ClassifyObjectChanges(reference, rescan, alignment.registration.transform,
                                      similarity, config));
  }
  result.registered = alignment.registration.success;
  result.registration = alignment.registration;
  result.register_ms = alignment.elapsed_ms;
  return result;
}

StatusOr<ChangeDetectionResult> DetectChanges(const AlignmentPipeline& pipeline,
                                              const SceneGraph& reference, const SceneGraph& rescan,
                                              const ChangeDetectionOptions& options) {
  SGALIGN_RETURN_IF_ERROR(ValidateChangeDetectionConfig(options.config));
  SGALIGN_ASSIGN_OR_RETURN(const RescanAlignment alignment,
                           AlignRescan(pipeline, reference, rescan, options.registration));
  return ClassifyAlignedRescan(reference, rescan, alignment, options.config);
}

}  // namespace sgalign

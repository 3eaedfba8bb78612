#include "sgalign/pipeline/frame_refinement.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "sgalign/geometry/icp.h"
#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {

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

namespace {

constexpr int kNormalNeighbours = 10;

// The matched objects of the first pass: per consistent assigned pair, a subsample of the
// source object's samples and a kd-tree of the reference object's.
struct MatchedObjects {
  std::vector<std::vector<Eigen::Vector3f>> src;
  std::vector<PointKdTree> ref;
  std::vector<std::vector<Eigen::Vector3f>> ref_normals;  // PCA normals of ref's points
  Eigen::Vector3f src_mean = Eigen::Vector3f::Zero();     // mean of the matched centres
  Eigen::Vector3f ref_mean = Eigen::Vector3f::Zero();
};

MatchedObjects CollectMatchedObjects(const SceneFeatures& src_world, const SceneFeatures& ref_world,
                                     const VerifiedMatching& first_pass, int points_per_object,
                                     bool normals = true) {
  MatchedObjects m;
  const int stride = std::max(1, src_world.num_points / std::max(points_per_object, 1));
  const auto samples = [](const SceneFeatures& f, int row, int step) {
    std::vector<Eigen::Vector3f> out;
    const Eigen::Index first = static_cast<Eigen::Index>(row) * f.num_points;
    for (int k = 0; k < f.num_points; k += step) out.emplace_back(f.points.row(first + k));
    return out;
  };
  for (std::size_t a = 0; a < first_pass.assignment.size(); ++a) {
    if (first_pass.assignment_consistent[a] == 0) continue;
    const int s = first_pass.assignment[a].src_row;
    const int r = first_pass.assignment[a].ref_row;
    m.src.push_back(samples(src_world, s, stride));
    m.ref.emplace_back(samples(ref_world, r, 1));
    if (normals) m.ref_normals.push_back(PcaNormals(m.ref.back(), kNormalNeighbours));
    m.src_mean += src_world.object_centres.row(s).transpose();
    m.ref_mean += ref_world.object_centres.row(r).transpose();
  }
  if (!m.src.empty()) {
    m.src_mean /= static_cast<float>(m.src.size());
    m.ref_mean /= static_cast<float>(m.src.size());
  }
  return m;
}

// The yaw about gravity with the translation that takes src_mean onto ref_mean.
Eigen::Matrix4f YawTranslation(float yaw, const Eigen::Vector3f& src_mean,
                               const Eigen::Vector3f& ref_mean) {
  const Eigen::Matrix4f turn = YawTranslationTransform(yaw, Eigen::Vector3f::Zero());
  return YawTranslationTransform(yaw, ref_mean - turn.topLeftCorner<3, 3>() * src_mean);
}

// Sum over the matched source objects' points of the squared distance to the nearest point of
// the reference object each is matched to, capped. Per object, not over all matched points: a
// rectangular room's shell (walls, floor) turned by 180 degrees lies on itself, but each wall
// then lies on the opposite one.
// Every `stride`-th source point only.
float TruncatedCost(const MatchedObjects& m, const Eigen::Matrix4f& t, float cap,
                    std::size_t stride) {
  const Eigen::Matrix3f r = t.topLeftCorner<3, 3>();
  const Eigen::Vector3f d = t.topRightCorner<3, 1>();
  const float cap2 = cap * cap;
  float cost = 0.F;
  for (std::size_t o = 0; o < m.src.size(); ++o) {
    for (std::size_t k = 0; k < m.src[o].size(); k += stride) {
      const auto nn = m.ref[o].Nearest(r * m.src[o][k] + d);
      cost += nn ? std::min(nn->squared_distance, cap2) : cap2;
    }
  }
  return cost;
}

// The motion a polish step may make: yaw about gravity + translation (4 DoF), or any small
// rotation + translation (6 DoF, which takes out a tilt of gravity between the two scans).
enum class PolishMotion { kYaw, kFull };

// The point-to-plane normal equations at transform t: each source object's points paired with
// the nearest point of its matched reference object only, pairs farther than `distance` left
// out. The unknowns are a rotation (wx, wy, wz) about the moved points' mean, then a
// translation; kYaw leaves wx and wy out (their rows stay zero). Linearising about that mean rather
// than the frame's origin keeps the rotation and the translation apart where the scenes lie far
// from their origin.
struct NormalEquations {
  Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
  double squared_residuals = 0.0;
  std::size_t pairs = 0;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
};

NormalEquations BuildNormalEquations(const MatchedObjects& m, const Eigen::Matrix4f& t,
                                     float distance, PolishMotion motion) {
  const float max_d2 = distance * distance;
  const Eigen::Matrix3f r = t.topLeftCorner<3, 3>();
  const Eigen::Vector3f d = t.topRightCorner<3, 1>();
  struct Pair {
    Eigen::Vector3d p, q, n;
  };
  std::vector<Pair> pairs;
  NormalEquations eq;
  for (std::size_t o = 0; o < m.src.size(); ++o) {
    for (const Eigen::Vector3f& x : m.src[o]) {
      const Eigen::Vector3f moved = r * x + d;
      const auto nn = m.ref[o].Nearest(moved);
      if (!nn || nn->squared_distance > max_d2) continue;
      const Eigen::Vector3d n = m.ref_normals[o][nn->index].cast<double>();
      if (n.squaredNorm() < 0.5) continue;
      pairs.push_back({moved.cast<double>(), m.ref[o].points()[nn->index].cast<double>(), n});
      eq.pivot += pairs.back().p;
    }
  }
  eq.pairs = pairs.size();
  if (pairs.empty()) return eq;
  eq.pivot /= static_cast<double>(pairs.size());
  for (const Pair& pr : pairs) {
    // d/dw of the moved point: w x (p - pivot); of the residual: (p - pivot) x n.
    const Eigen::Vector3d arm = (pr.p - eq.pivot).cross(pr.n);
    Eigen::Matrix<double, 6, 1> j;
    j << arm, pr.n;
    if (motion == PolishMotion::kYaw) j.head<2>().setZero();
    const double res = (pr.p - pr.q).dot(pr.n);
    eq.jtj += j * j.transpose();
    eq.jtr += j * res;
    eq.squared_residuals += res * res;
  }
  return eq;
}

// The share of one matched source object's samples that the transform lays within `distance` of
// its counterpart's points. Where the two scans see different parts of an object even the true
// pose leaves some samples far from the counterpart, so this, not a mean distance, says whether
// the object fits.
float ObjectInlierShare(const MatchedObjects& m, std::size_t o, const Eigen::Matrix4f& t,
                        float distance) {
  const Eigen::Matrix3f r = t.topLeftCorner<3, 3>();
  const Eigen::Vector3f d = t.topRightCorner<3, 1>();
  int in = 0;
  for (const Eigen::Vector3f& p : m.src[o]) {
    const auto nn = m.ref[o].Nearest(r * p + d);
    in += nn && nn->squared_distance < distance * distance ? 1 : 0;
  }
  return m.src[o].empty() ? 0.F : static_cast<float>(in) / static_cast<float>(m.src[o].size());
}

// The distance within which a polished sample counts as lying on its counterpart: twice the
// finest ICP distance (the polish's own inlier test), 0.12 m without polishing.
float InlierDistance(const FrameRefinementConfig& config) {
  return config.icp_distances.empty() ? 0.12F : 2.F * config.icp_distances.back();
}

// How well a transform lays the consistent assigned pairs of a matching onto each other: per
// pair, the invariant similarity times the share of the source object's samples within
// `distance` of its counterpart's points, summed. The centre test that makes a pair consistent
// grows with the objects' size (a partial wall's centre moves with the part seen), so under a
// wrong pose many pairs stay consistent; their points do not lie on each other.
float PointAgreement(const SceneFeatures& src_world, const SceneFeatures& ref_world,
                     const VerifiedMatching& matching, const RowMatrixXf& invariant,
                     const Eigen::Matrix4f& t, int points_per_object, float distance) {
  const MatchedObjects m =
      CollectMatchedObjects(src_world, ref_world, matching, points_per_object, false);
  float sum = 0.F;
  std::size_t o = 0;
  for (std::size_t a = 0; a < matching.assignment.size(); ++a) {
    if (matching.assignment_consistent[a] == 0) continue;
    const float sim =
        std::max(0.F, invariant(matching.assignment[a].src_row, matching.assignment[a].ref_row));
    sum += sim * ObjectInlierShare(m, o++, t, distance);
  }
  return sum;
}

// Point-to-plane ICP (BuildNormalEquations), `iterations` Gauss-Newton steps at most. Point-to-
// plane lets the part of a wall one scene sees slide along the part the other sees, where
// point-to-point would pull the two parts onto each other.
Eigen::Matrix4f PlaneIcp(const MatchedObjects& m, Eigen::Matrix4f t, float distance, int iterations,
                         PolishMotion motion) {
  for (int it = 0; it < iterations; ++it) {
    const NormalEquations eq = BuildNormalEquations(m, t, distance, motion);
    const std::size_t unknowns = motion == PolishMotion::kFull ? 6 : 4;
    if (eq.pairs < 2 * unknowns) break;
    // The damping also keeps kYaw's zero rows solvable (their step is then exactly zero).
    const Eigen::Matrix<double, 6, 6> lhs =
        eq.jtj + 1e-6 * static_cast<double>(eq.pairs) * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> step = lhs.ldlt().solve(-eq.jtr);
    if (!step.allFinite()) break;
    const Eigen::Vector3d w = step.head<3>();
    const Eigen::Vector3d shift = step.tail<3>();
    const double angle = w.norm();
    const Eigen::Matrix3d turn = angle > 0.0
                                     ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                     : Eigen::Matrix3d::Identity();
    // p' = turn (p - pivot) + pivot + shift.
    Eigen::Matrix4f update = Eigen::Matrix4f::Identity();
    update.topLeftCorner<3, 3>() = turn.cast<float>();
    update.topRightCorner<3, 1>() = (eq.pivot + shift - turn * eq.pivot).cast<float>();
    t = update * t;
    if (std::max(angle, shift.cwiseAbs().maxCoeff()) < 1e-5) break;  // radians and metres
  }
  return t;
}

// The angle between gravity moved by the transform and gravity, radians.
float Tilt(const Eigen::Matrix4f& t) { return std::acos(std::clamp(t(2, 2), -1.F, 1.F)); }

// How far the tilt of a 6-DoF result stands out of the fit's own noise: the squared Mahalanobis
// length of its tilt (the rotation about the horizontal axes) under the covariance
// sigma^2 (J^T J)^-1 of the point-to-plane fit at that result, sigma^2 the residuals' variance.
// Few objects, or objects that do not pin "up" (no floor, no tops), leave the tilt loose and
// this small.
double TiltSignificance(const MatchedObjects& m, const Eigen::Matrix4f& t, float distance) {
  const NormalEquations eq = BuildNormalEquations(m, t, distance, PolishMotion::kFull);
  if (eq.pairs <= 6) return 0.0;
  const double sigma2 = eq.squared_residuals / static_cast<double>(eq.pairs - 6);
  const Eigen::Matrix<double, 6, 6> info =
      eq.jtj + 1e-9 * static_cast<double>(eq.pairs) * Eigen::Matrix<double, 6, 6>::Identity();
  const Eigen::Matrix<double, 6, 6> cov = sigma2 * info.inverse();
  // Small tilt: R e_z = (wy, -wx, 1).
  const Eigen::Vector2d w(-static_cast<double>(t(1, 2)), static_cast<double>(t(0, 2)));
  const Eigen::Matrix2d c = cov.topLeftCorner<2, 2>();
  const Eigen::Vector2d x = c.ldlt().solve(w);
  return x.allFinite() ? w.dot(x) : 0.0;
}

// Whether a 6-DoF result's tilt is kept: within max_tilt and standing out of the fit's noise.
bool KeepTilt(const MatchedObjects& m, const Eigen::Matrix4f& t,
              const FrameRefinementConfig& config) {
  return Tilt(t) <= config.max_tilt &&
         TiltSignificance(m, t, config.icp_distances.back()) >= config.min_tilt_significance;
}

// ICP about gravity through the distances, then, where a tilt is allowed, with any rotation
// through all but the coarsest distance (KeepTilt decides which of the two is returned).
Eigen::Matrix4f Polish(const MatchedObjects& m, Eigen::Matrix4f t,
                       const FrameRefinementConfig& config) {
  for (float distance : config.icp_distances) {
    t = PlaneIcp(m, t, distance, config.icp_iterations, PolishMotion::kYaw);
  }
  if (config.max_tilt <= 0.F) return t;
  Eigen::Matrix4f tilted = t;
  for (std::size_t i = config.icp_distances.size() > 1 ? 1 : 0; i < config.icp_distances.size();
       ++i) {
    tilted =
        PlaneIcp(m, tilted, config.icp_distances[i], config.icp_iterations, PolishMotion::kFull);
  }
  return KeepTilt(m, tilted, config) ? tilted : t;
}

// The winner once more at the finest distance, with any rotation where a tilt is allowed.
Eigen::Matrix4f FinalPolish(const MatchedObjects& m, const Eigen::Matrix4f& t,
                            const FrameRefinementConfig& config) {
  const float fine = config.icp_distances.back();
  if (config.max_tilt > 0.F) {
    const Eigen::Matrix4f full = PlaneIcp(m, t, fine, config.icp_iterations, PolishMotion::kFull);
    if (KeepTilt(m, full, config)) return full;
  }
  return PlaneIcp(m, t, fine, config.icp_iterations, PolishMotion::kYaw);
}

}  // namespace

Eigen::Matrix4f PolishedTransform(const SceneFeatures& src_world, const SceneFeatures& ref_world,
                                  const VerifiedMatching& first_pass,
                                  const FrameRefinementConfig& config) {
  // The consistent assigned pairs are the first pass's verified matches; its transform may
  // still be off by degrees, or turned by 90-180 degrees where a few large objects are
  // consistent with several poses. ICP from it is kept when it lays most matched objects onto
  // their counterparts; otherwise the yaw is searched again on the matched objects' points:
  // every yaw of a grid (with the matched centres' translation) is scored, the best few refined
  // by ICP, and the one with the highest inlier score kept.
  const MatchedObjects m =
      CollectMatchedObjects(src_world, ref_world, first_pass, config.points_per_object);
  if (m.src.size() < 3 || config.icp_distances.empty()) return first_pass.transform;
  // A start's ICP result is judged by the sum over the matched objects of their inlier shares
  // within InlierDistance (each object weighs the same: a wrong match of the first pass then
  // costs one object, not the pose); an object whose share is at least a half fits.
  const float inlier_distance = InlierDistance(config);
  struct Candidate {
    Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
    float score = -1.F;
    int fitting = 0;
    std::vector<char> mask;
  };
  const auto from = [&](Eigen::Matrix4f t) {
    t = Polish(m, t, config);
    Candidate c;
    c.transform = t;
    c.score = 0.F;
    c.mask.assign(m.src.size(), 0);
    for (std::size_t o = 0; o < m.src.size(); ++o) {
      const float share = ObjectInlierShare(m, o, t, inlier_distance);
      c.score += share;
      if (share >= 0.5F) {
        c.mask[o] = 1;
        ++c.fitting;
      }
    }
    return c;
  };
  // ICP from the first pass's transform; the yaw grid only when that fits too few objects.
  Candidate best = from(first_pass.transform);
  const int enough =
      static_cast<int>(std::ceil(config.accept_fitting_share * static_cast<float>(m.src.size())));
  if (best.fitting < enough) {
    std::vector<std::pair<float, Eigen::Matrix4f>> starts;
    const float coarse = config.icp_distances.front();
    const std::size_t stride = static_cast<std::size_t>(
        std::max(1, config.points_per_object / std::max(1, config.search_points_per_object)));
    for (int step = 0; step < config.yaw_steps; ++step) {
      const float yaw = 2.F * static_cast<float>(M_PI) * static_cast<float>(step) /
                        static_cast<float>(config.yaw_steps);
      const Eigen::Matrix4f t = YawTranslation(yaw, m.src_mean, m.ref_mean);
      starts.emplace_back(TruncatedCost(m, t, coarse, stride), t);
    }
    const std::size_t keep =
        std::min<std::size_t>(starts.size(), static_cast<std::size_t>(config.icp_starts));
    std::partial_sort(starts.begin(), starts.begin() + static_cast<std::ptrdiff_t>(keep),
                      starts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t i = 0; i < keep; ++i) {
      Candidate c = from(starts[i].second);
      if (c.score > best.score) best = std::move(c);
    }
  }
  // The winner once more on the objects it fits alone.
  if (best.fitting >= 3) {
    MatchedObjects fitting;
    for (std::size_t o = 0; o < m.src.size(); ++o) {
      if (best.mask[o] == 0) continue;
      fitting.src.push_back(m.src[o]);
      fitting.ref.emplace_back(m.ref[o].points());
      fitting.ref_normals.push_back(m.ref_normals[o]);
    }
    best.transform = FinalPolish(fitting, best.transform, config);
  }
  return best.transform;
}

namespace {

// The consistent assigned pairs (source row, reference row), ascending.
std::vector<std::pair<int, int>> ConsistentPairs(const VerifiedMatching& matching) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t a = 0; a < matching.assignment.size(); ++a) {
    if (matching.assignment_consistent[a] != 0) {
      out.emplace_back(matching.assignment[a].src_row, matching.assignment[a].ref_row);
    }
  }
  return out;
}

// The similarities of a matching's consistent assigned pairs, summed (negative ones as 0).
// With the invariant model's similarities this says how well a refined matching agrees with the
// pose-free evidence: the world-frame model matches by place, so under any pose its pairs are
// consistent with that pose; the invariant model says whether they are the same objects. With
// the refined (frame-aware) similarities it judges the frame instead
// (FrameRefinementConfig::input_frame_similarity_judge): the frame-aware model's cosine of a
// pair drops where the transform turns the source object against its counterpart.
float Agreement(const VerifiedMatching& matching, const RowMatrixXf& similarity) {
  float sum = 0.F;
  for (const auto& [s, r] : ConsistentPairs(matching)) sum += std::max(0.F, similarity(s, r));
  return sum;
}

// The two scenes of a refinement and what every round needs of them.
struct RefinementScenes {
  const SceneFeatures& src_world;
  const SceneFeatures& ref_world;
  const RowMatrixXf& invariant;  // the first pass's similarities
  std::vector<float> src_radii;  // ObjectRadii, once per pair
  std::vector<float> ref_radii;
};

// FrameRefinementConfig::point_ranking, on the refinement's result (the ranking is its output
// only: the rounds and poses go by the assignment): under the matching's transform each
// consistent candidate's agreement becomes the share of the source object's samples within
// `distance` of the candidate's points, and the ranking is sorted again by similarity + bonus *
// agreement (the order the verification uses, match_verification.h). The centre test stays
// what makes a pair consistent. One radius search per sample over all of the reference's
// object points (object j's at [j * num_points, (j + 1) * num_points)) gives every object's
// share at once.
void RankByPointOverlap(const SceneFeatures& src_world, const SceneFeatures& ref_world,
                        const FrameRefinementConfig& config, float distance, float bonus,
                        VerifiedMatching* matching) {
  std::vector<Eigen::Vector3f> all;
  all.reserve(static_cast<std::size_t>(ref_world.points.rows()));
  for (Eigen::Index k = 0; k < ref_world.points.rows(); ++k)
    all.emplace_back(ref_world.points.row(k));
  const PointKdTree tree(std::move(all));
  const int per_object = ref_world.num_points;
  const int stride = std::max(1, src_world.num_points / std::max(config.points_per_object, 1));
  const Eigen::Matrix3f r = matching->transform.topLeftCorner<3, 3>();
  const Eigen::Vector3f d = matching->transform.topRightCorner<3, 1>();
  const std::size_t m = static_cast<std::size_t>(ref_world.num_objects());
  std::vector<int> hits(m);
  std::vector<int> last_sample(m);
  std::vector<Neighbour> near;
  for (std::size_t i = 0; i < matching->ranking.size(); ++i) {
    std::vector<RankedCandidate>& ranked = matching->ranking[i];
    std::fill(hits.begin(), hits.end(), 0);
    std::fill(last_sample.begin(), last_sample.end(), -1);
    int samples = 0;
    const Eigen::Index first = static_cast<Eigen::Index>(i) * src_world.num_points;
    for (int k = 0; k < src_world.num_points; k += stride, ++samples) {
      tree.WithinRadius(r * src_world.points.row(first + k).transpose() + d, distance, near);
      for (const Neighbour& n : near) {
        const std::size_t j = n.index / static_cast<std::uint32_t>(per_object);
        if (last_sample[j] == samples) continue;  // this sample already counted for j
        last_sample[j] = samples;
        ++hits[j];
      }
    }
    for (RankedCandidate& c : ranked) {
      if (!c.consistent) continue;
      c.agreement = samples == 0 ? 0.F
                                 : static_cast<float>(hits[static_cast<std::size_t>(c.ref_row)]) /
                                       static_cast<float>(samples);
      c.rescored = std::max(0.F, c.score) * c.agreement;
    }
    const auto value = [&](const RankedCandidate& c) { return c.score + bonus * c.agreement; };
    std::stable_sort(
        ranked.begin(), ranked.end(),
        [&](const RankedCandidate& a, const RankedCandidate& b) { return value(a) > value(b); });
  }
}

// What a round's transform must leave for its matching to stand (else the caller keeps what it
// had): `verification.fit.min_consistent` consistent pairs among the assigned ones, as a polished
// transform must (it came from the previous pass's pairs and may have drifted off them), or
// among the sources' candidates, the count the centre fit itself verifies by.
enum class RoundSupport { kAssigned, kCandidates };

// One round under a transform (the previous pass's, polished on its consistent pairs; or the
// input frame): embed both scenes in the shared frame, verify and assign under it.
StatusOr<RefinedMatching> RefineAt(const model::SgalignerModel& frame_model,
                                   const RefinementScenes& scenes, const Eigen::Matrix4f& prior,
                                   RoundSupport support, model::Modalities modalities,
                                   const MatchVerificationConfig& verification,
                                   const FrameRefinementConfig& config,
                                   model::EmbeddingWorkspace* workspace) {
  const SceneFeatures& src_world = scenes.src_world;
  const SceneFeatures& ref_world = scenes.ref_world;
  SGALIGN_ASSIGN_OR_RETURN(const SceneFeatures moved, TransformedWorldFeatures(src_world, prior));
  // The paper-faithful model's frame: both scenes relative to the (moved) source's centre.
  model::SceneEmbeddings src_emb;
  model::SceneEmbeddings ref_emb;
  SGALIGN_RETURN_IF_ERROR(frame_model.Embed(moved, moved.centre, modalities, workspace, &src_emb)
                              .WithContext("refinement, source"));
  SGALIGN_RETURN_IF_ERROR(
      frame_model.Embed(ref_world, moved.centre, modalities, workspace, &ref_emb)
          .WithContext("refinement, reference"));
  RefinedMatching out;
  out.similarity = ComputePairSimilarity(src_emb.joint, ref_emb.joint);
  if (config.frame_weight < 1.F) {
    const float w = config.frame_weight;
    out.similarity.src_ref = w * out.similarity.src_ref + (1.F - w) * scenes.invariant;
  }
  // The polished transform is the verified one: consistency and ranking as in the first pass.
  MatchVerificationConfig c = verification;
  c.verify = true;
  c.known_transform = prior;
  SGALIGN_ASSIGN_OR_RETURN(
      out.matching,
      VerifyAndAssign(out.similarity.src_ref, src_world.object_centres, ref_world.object_centres, c,
                      scenes.src_radii, scenes.ref_radii));
  // Too few consistent matches under the transform: the caller keeps the first pass.
  const int consistent = support == RoundSupport::kAssigned ? ConsistentAssigned(out.matching)
                                                            : out.matching.consistent_sources;
  if (consistent < verification.fit.min_consistent) {
    out.matching.verified = false;
    out.matching.failure_reason = "refinement: too few consistent matches";
  }
  return out;
}

}  // namespace

Status ValidateFrameRefinementConfig(const FrameRefinementConfig& config) {
  if (!std::isfinite(config.frame_weight) || config.frame_weight < 0.F ||
      config.frame_weight > 1.F) {
    return InvalidArgument("frame_weight {} is out of range 0..1", config.frame_weight);
  }
  if (!std::isfinite(config.max_tilt) || config.max_tilt < 0.F) {
    return InvalidArgument("max_tilt {} is not a non-negative angle in radians", config.max_tilt);
  }
  if (!std::isfinite(config.min_tilt_significance) || config.min_tilt_significance < 0.F) {
    return InvalidArgument("min_tilt_significance {} is negative", config.min_tilt_significance);
  }
  if (config.rounds < 1) return InvalidArgument("rounds {} is below 1", config.rounds);
  if (config.alternatives < 0) {
    return InvalidArgument("alternatives {} is negative", config.alternatives);
  }
  if (!std::isfinite(config.alternative_support) || config.alternative_support < 0.F) {
    return InvalidArgument("alternative_support {} is negative", config.alternative_support);
  }
  if (config.turns < 0) return InvalidArgument("turns {} is negative", config.turns);
  if (!std::isfinite(config.turn_support) || config.turn_support < 0.F) {
    return InvalidArgument("turn_support {} is negative", config.turn_support);
  }
  if (!std::isfinite(config.input_frame_support) || config.input_frame_support < 0.F) {
    return InvalidArgument("input_frame_support {} is negative", config.input_frame_support);
  }
  return Status::Ok();
}

StatusOr<RefinedMatching> RefineInSharedFrame(
    const model::SgalignerModel& frame_model, const SceneFeatures& src_world,
    const SceneFeatures& ref_world, const RowMatrixXf& invariant,
    const VerifiedMatching& first_pass, model::Modalities modalities,
    const MatchVerificationConfig& verification, const FrameRefinementConfig& config,
    model::EmbeddingWorkspace* workspace) {
  SGALIGN_RETURN_IF_ERROR(ValidateFrameRefinementConfig(config));
  if (invariant.rows() != src_world.num_objects() || invariant.cols() != ref_world.num_objects()) {
    return FailedPrecondition(
        "refinement: the first pass ranked {} x {} objects, the frame model's features hold {} x "
        "{}",
        invariant.rows(), invariant.cols(), src_world.num_objects(), ref_world.num_objects());
  }
  if (!first_pass.verified) {
    return FailedPrecondition("refinement needs a verified first pass");
  }
  const RefinementScenes scenes{src_world, ref_world, invariant, ObjectRadii(src_world),
                                ObjectRadii(ref_world)};
  // The kept result, its ranking's bonus from the points where it stands.
  const auto finish = [&](RefinedMatching kept) -> RefinedMatching {
    if (config.point_ranking && kept.matching.verified) {
      RankByPointOverlap(src_world, ref_world, config, InlierDistance(config),
                         verification.consistency_bonus, &kept.matching);
    }
    return kept;
  };
  // The rounds from a start; `polished_start`: the start's polished transform where the caller
  // has it already.
  const auto refine_from =
      [&](const VerifiedMatching& start,
          const std::optional<Eigen::Matrix4f>& polished_start) -> StatusOr<RefinedMatching> {
    RefinedMatching out;
    const VerifiedMatching* previous = &start;
    std::vector<std::pair<int, int>> previous_pairs = ConsistentPairs(start);
    for (int round = 0; round < config.rounds; ++round) {
      const Eigen::Matrix4f prior =
          round == 0 && polished_start ? *polished_start
                                       : PolishedTransform(src_world, ref_world, *previous, config);
      SGALIGN_ASSIGN_OR_RETURN(RefinedMatching next,
                               RefineAt(frame_model, scenes, prior, RoundSupport::kAssigned,
                                        modalities, verification, config, workspace));
      if (round > 0 && !next.matching.verified) break;
      std::vector<std::pair<int, int>> pairs = ConsistentPairs(next.matching);
      const bool same_pairs = pairs == previous_pairs;
      out = std::move(next);
      // The same consistent pairs would polish the same transform again.
      if (!out.matching.verified || same_pairs) break;
      previous = &out.matching;
      previous_pairs = std::move(pairs);
    }
    return out;
  };
  // The invariant model's own ranking and assignment under a given transform (no embedding).
  const auto invariant_under = [&](const Eigen::Matrix4f& t) -> StatusOr<VerifiedMatching> {
    MatchVerificationConfig fit = verification;
    fit.known_transform = t;
    return VerifyAndAssign(invariant, src_world.object_centres, ref_world.object_centres, fit,
                           scenes.src_radii, scenes.ref_radii);
  };
  // The input frame (FrameRefinementConfig::input_frame): one more pose, judged by how well the
  // invariant model's own pairs under it lie on each other (PointAgreement) against a pose the
  // first pass's candidates give, and taken as given (no polish) where it comes near enough.
  // It is checked first against the first pass's polished pose (a polish, no embedding): where
  // it does at least as well the pose search is skipped. Otherwise it is checked against the
  // kept result of that search, with `input_frame_support`: a polished first pass that is wrong
  // may fit less well than the search's result, so the prior's margin is kept for that.
  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
  const float inlier_distance = InlierDistance(config);
  VerifiedMatching at_input;
  float fit_input = 0.F;
  if (config.input_frame) {
    SGALIGN_ASSIGN_OR_RETURN(at_input, invariant_under(identity));
    if (ConsistentAssigned(at_input) >= verification.fit.min_consistent) {
      fit_input = PointAgreement(src_world, ref_world, at_input, invariant, identity,
                                 config.points_per_object, inlier_distance);
    }
  }
  const auto input_frame_beats = [&](const Eigen::Matrix4f& pose, float support) -> StatusOr<bool> {
    SGALIGN_ASSIGN_OR_RETURN(const VerifiedMatching at_pose, invariant_under(pose));
    const float fit_pose = PointAgreement(src_world, ref_world, at_pose, invariant, pose,
                                          config.points_per_object, inlier_distance);
    return fit_input >= support * fit_pose;
  };
  // The world-frame model's matching in the input frame stands as the paper-faithful pipeline's
  // own verification would: enough sources with a consistent candidate. Its similarities of
  // partial objects are often below the assignment's threshold, and where the assigned pairs
  // had to be consistent its ranking was lost to the first pass's on small and predicted graphs.
  const auto in_input_frame = [&]() -> StatusOr<RefinedMatching> {
    return RefineAt(frame_model, scenes, identity, RoundSupport::kCandidates, modalities,
                    verification, config, workspace);
  };
  bool input_frame_refused = false;  // taken, but the world-frame model found too few pairs
  std::optional<Eigen::Matrix4f> polished_first;  // the first round's prior, once computed
  if (fit_input > 0.F) {
    polished_first = PolishedTransform(src_world, ref_world, first_pass, config);
    SGALIGN_ASSIGN_OR_RETURN(const bool beats, input_frame_beats(*polished_first, 1.F));
    if (beats) {
      SGALIGN_ASSIGN_OR_RETURN(RefinedMatching given, in_input_frame());
      if (given.matching.verified) return finish(std::move(given));
      input_frame_refused = true;
    }
  }
  SGALIGN_ASSIGN_OR_RETURN(RefinedMatching out, refine_from(first_pass, polished_first));
  // Other poses the first pass's candidates support: the fit again without every candidate
  // consistent with the poses tried so far. A room's shell fits itself turned by 90 or 180
  // degrees, and a few wrong matches may outvote the right ones. The refined result whose
  // consistent assigned pairs the invariant model finds most alike is kept (Agreement).
  RowMatrixXf masked;  // the first pass's similarities less the candidates tried
  const VerifiedMatching* tried = &first_pass;
  VerifiedMatching alternative;
  for (int a = 0; a < config.alternatives; ++a) {
    if (a == 0) masked = invariant;
    for (std::size_t i = 0; i < tried->ranking.size(); ++i) {
      for (const RankedCandidate& c : tried->ranking[i]) {
        if (c.consistent) masked(static_cast<Eigen::Index>(i), c.ref_row) = -1.F;
      }
    }
    MatchVerificationConfig fit = verification;
    fit.known_transform.reset();
    SGALIGN_ASSIGN_OR_RETURN(
        const VerifiedMatching pose,
        VerifyNodeMatches(masked, src_world.object_centres, ref_world.object_centres, fit,
                          scenes.src_radii, scenes.ref_radii));
    if (!pose.verified ||
        static_cast<float>(pose.consistent_sources) <
            config.alternative_support * static_cast<float>(first_pass.consistent_sources)) {
      break;
    }
    SGALIGN_ASSIGN_OR_RETURN(alternative, invariant_under(pose.transform));
    SGALIGN_ASSIGN_OR_RETURN(RefinedMatching other, refine_from(alternative, std::nullopt));
    if (other.matching.verified &&
        (!out.matching.verified ||
         Agreement(other.matching, invariant) > Agreement(out.matching, invariant))) {
      out = std::move(other);
    }
    tried = &alternative;
  }
  // Turned poses of the kept result (FrameRefinementConfig::turns), judged by the invariant
  // model's own assignment under each transform (invariant_under); a turned pose is refined
  // where that comes near the kept pose's, and kept where it beats it after refinement.
  if (config.turns > 0 && out.matching.verified) {
    SGALIGN_ASSIGN_OR_RETURN(const VerifiedMatching kept, invariant_under(out.matching.transform));
    float best_agreement = Agreement(kept, invariant);
    Eigen::Vector3f pivot = Eigen::Vector3f::Zero();
    const std::vector<std::pair<int, int>> pairs = ConsistentPairs(out.matching);
    for (const auto& pair : pairs) pivot += ref_world.object_centres.row(pair.second).transpose();
    pivot /= static_cast<float>(std::max<std::size_t>(1, pairs.size()));
    const Eigen::Matrix4f base = out.matching.transform;
    const float gate = config.turn_support * best_agreement;
    for (int k = 1; k <= config.turns; ++k) {
      const float yaw = 2.F * static_cast<float>(M_PI) * static_cast<float>(k) /
                        static_cast<float>(config.turns + 1);
      SGALIGN_ASSIGN_OR_RETURN(const VerifiedMatching turned,
                               invariant_under(YawTranslation(yaw, pivot, pivot) * base));
      if (ConsistentAssigned(turned) < verification.fit.min_consistent ||
          Agreement(turned, invariant) < gate) {
        continue;
      }
      SGALIGN_ASSIGN_OR_RETURN(RefinedMatching other, refine_from(turned, std::nullopt));
      if (!other.matching.verified) continue;
      SGALIGN_ASSIGN_OR_RETURN(const VerifiedMatching judged,
                               invariant_under(other.matching.transform));
      const float agreement = Agreement(judged, invariant);
      if (agreement > best_agreement) {
        best_agreement = agreement;
        out = std::move(other);
      }
    }
  }
  // The input frame against the kept pose, where the first pass's polished pose held it off:
  // taken where it has the support on the points, or, below it, where the frame-aware model
  // finds its pairs more alike than the kept pose's.
  if (fit_input > 0.F && !input_frame_refused) {
    const Eigen::Matrix4f kept =
        out.matching.verified ? out.matching.transform : first_pass.transform;
    SGALIGN_ASSIGN_OR_RETURN(const bool beats, input_frame_beats(kept, config.input_frame_support));
    const bool judge = config.input_frame_similarity_judge && out.matching.verified;
    if (beats || judge) {
      SGALIGN_ASSIGN_OR_RETURN(RefinedMatching given, in_input_frame());
      if (given.matching.verified &&
          (beats || Agreement(given.matching, given.similarity.src_ref) >
                        Agreement(out.matching, out.similarity.src_ref))) {
        out = std::move(given);
      }
    }
  }
  return finish(std::move(out));
}

}  // namespace sgalign

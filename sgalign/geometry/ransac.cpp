// This module's RANSAC (robust_fit.h). Paper Sec. 3.4 uses "RANSAC or one of its recent variants";
// this is plain RANSAC with MSAC scoring, an exact pre-rejection test and LO-style refits.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/robust_fit.h"

namespace sgalign {
namespace {

// Uniform integer in [0, n) from a 64-bit engine, by rejection (portable, unlike std's
// distributions, so a seed gives the same result everywhere).
std::uint32_t UniformIndex(std::mt19937_64& rng, std::uint32_t n) {
  const std::uint64_t range = n;
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() -
                              std::numeric_limits<std::uint64_t>::max() % range;
  std::uint64_t x = rng();
  while (x >= limit) x = rng();
  return static_cast<std::uint32_t>(x % range);
}

struct Score {
  double loss = std::numeric_limits<double>::infinity();  // MSAC: sum of min(r^2, tau^2)
  std::uint32_t inliers = 0;
};

Score ScoreModel(std::span<const PointCorrespondence> c, const Eigen::Matrix3f& r,
                 const Eigen::Vector3f& t, float tau) {
  const float tau2 = tau * tau;
  double loss = 0.0;
  std::uint32_t count = 0;
  for (const auto& x : c) {
    const float d2 = (r * x.source + t - x.reference).squaredNorm();
    if (d2 < tau2) {
      ++count;
      loss += d2;
    } else {
      loss += tau2;
    }
  }
  return {loss, count};
}

// Samples needed so that one all-inlier 3-sample is drawn with probability `confidence` when a
// fraction w of the correspondences are inliers: log(1 - p) / log(1 - w^3).
std::int64_t RequiredIterations(double w, double confidence, std::int64_t cap) {
  const double w3 = w * w * w;
  if (w3 >= 1.0) return 1;
  if (w3 <= 0.0) return cap;
  const double k = std::log(1.0 - confidence) / std::log(1.0 - w3);
  if (!std::isfinite(k) || k >= static_cast<double>(cap)) return cap;
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(k)));
}

// A sample whose triangle is thinner than the inlier threshold does not fix the rotation well.
bool WellShaped(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                float min_height) {
  const float longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  if (longest <= 0.F) return false;
  return (b - a).cross(c - a).norm() / longest >= min_height;
}

}  // namespace

std::vector<std::uint32_t> CorrespondenceInliers(std::span<const PointCorrespondence> correspondences,
                                                 const Eigen::Matrix4f& transform, float threshold) {
  const Eigen::Matrix3f r = transform.topLeftCorner<3, 3>();
  const Eigen::Vector3f t = transform.topRightCorner<3, 1>();
  const float tau2 = threshold * threshold;
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < correspondences.size(); ++i) {
    const auto& x = correspondences[i];
    if ((r * x.source + t - x.reference).squaredNorm() < tau2) out.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

std::optional<Eigen::Matrix4f> RefitOnCorrespondences(
    std::span<const PointCorrespondence> correspondences, std::span<const std::uint32_t> subset) {
  std::vector<Eigen::Vector3f> src;
  std::vector<Eigen::Vector3f> ref;
  src.reserve(subset.size());
  ref.reserve(subset.size());
  for (std::uint32_t i : subset) {
    src.push_back(correspondences[i].source);
    ref.push_back(correspondences[i].reference);
  }
  return FitRigidTransform(src, ref);
}

RigidFit FitRigidRansac(std::span<const PointCorrespondence> c, const RansacConfig& config) {
  RigidFit fit;
  const auto n = static_cast<std::uint32_t>(c.size());
  if (n < 3) {
    fit.failure_reason = "fewer than 3 correspondences (" + std::to_string(n) + ")";
    return fit;
  }
  const float tau = config.inlier_threshold;
  std::mt19937_64 rng(config.seed);
  const std::int64_t cap = std::max(1, config.max_iterations);
  std::int64_t needed = cap;

  Score best;
  Eigen::Matrix3f best_r = Eigen::Matrix3f::Identity();
  Eigen::Vector3f best_t = Eigen::Vector3f::Zero();
  bool have_model = false;

  std::int64_t it = 0;
  for (; it < needed; ++it) {
    const std::uint32_t i = UniformIndex(rng, n);
    std::uint32_t j = UniformIndex(rng, n - 1);
    if (j >= i) ++j;
    std::uint32_t k = UniformIndex(rng, n - 2);
    // Map k onto [0, n) \ {i, j} in increasing order of the two excluded indices.
    const std::uint32_t lo = std::min(i, j);
    const std::uint32_t hi = std::max(i, j);
    if (k >= lo) ++k;
    if (k >= hi) ++k;
    const auto& a = c[i];
    const auto& b = c[j];
    const auto& d = c[k];
    // Pre-rejection: for inliers, |T p_a - T p_b| = |p_a - p_b| and both images are within tau
    // of q_a, q_b, so the edge lengths differ by less than 2 tau. No inlier sample is rejected.
    const float slack = 2.F * tau;
    if (std::abs((a.source - b.source).norm() - (a.reference - b.reference).norm()) >= slack ||
        std::abs((b.source - d.source).norm() - (b.reference - d.reference).norm()) >= slack ||
        std::abs((d.source - a.source).norm() - (d.reference - a.reference).norm()) >= slack) {
      continue;
    }
    if (!WellShaped(a.source, b.source, d.source, tau) ||
        !WellShaped(a.reference, b.reference, d.reference, tau)) {
      continue;
    }
    Eigen::Matrix3f ps;
    Eigen::Matrix3f qs;
    ps << a.source, b.source, d.source;
    qs << a.reference, b.reference, d.reference;
    const Eigen::Matrix4f m = Eigen::umeyama(ps, qs, /*with_scaling=*/false);
    if (!m.allFinite()) continue;
    ++fit.hypotheses;
    Eigen::Matrix3f r = m.topLeftCorner<3, 3>();
    Eigen::Vector3f t = m.topRightCorner<3, 1>();
    Score s = ScoreModel(c, r, t, tau);
    if (s.loss >= best.loss) continue;
    // Local optimisation: a least-squares refit on the new best model's inliers usually gains
    // inliers, which tightens the termination bound early.
    if (s.inliers >= 3) {
      const Eigen::Matrix4f cur = MakeRigidTransform(r, t);
      const auto inl = CorrespondenceInliers(c, cur, tau);
      if (const auto refit = RefitOnCorrespondences(c, inl)) {
        const Eigen::Matrix3f r2 = refit->topLeftCorner<3, 3>();
        const Eigen::Vector3f t2 = refit->topRightCorner<3, 1>();
        const Score s2 = ScoreModel(c, r2, t2, tau);
        if (s2.loss < s.loss) {
          r = r2;
          t = t2;
          s = s2;
        }
      }
    }
    best = s;
    best_r = r;
    best_t = t;
    have_model = true;
    needed = std::min(cap, RequiredIterations(static_cast<double>(best.inliers) / n,
                                              config.confidence, cap));
  }
  fit.iterations = static_cast<int>(it);
  if (!have_model) {
    fit.failure_reason = "no non-degenerate consistent 3-point sample among " +
                         std::to_string(n) + " correspondences";
    return fit;
  }

  // Final least-squares refit on the inliers, repeated while the inlier set grows.
  Eigen::Matrix4f transform = MakeRigidTransform(best_r, best_t);
  std::vector<std::uint32_t> inliers = CorrespondenceInliers(c, transform, tau);
  for (int round = 0; round < config.refinement_rounds; ++round) {
    const auto refit = RefitOnCorrespondences(c, inliers);
    if (!refit) break;
    auto next = CorrespondenceInliers(c, *refit, tau);
    if (next.size() < inliers.size()) break;
    const bool same = next == inliers;
    transform = *refit;
    inliers = std::move(next);
    if (same) break;
  }
  fit.success = true;
  fit.transform = transform;
  fit.inliers = std::move(inliers);
  return fit;
}

RigidFit FitRigidRobust(std::span<const PointCorrespondence> correspondences,
                        const RansacConfig& config, RobustEstimator estimator) {
  switch (estimator) {
    case RobustEstimator::kPclRansac:
      return FitRigidPclRansac(correspondences, config);
    case RobustEstimator::kRansac:
      break;
  }
  return FitRigidRansac(correspondences, config);
}

}  // namespace sgalign

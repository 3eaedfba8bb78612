#include "sgalign/matching/match_verification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {
namespace {

std::vector<Eigen::Vector3f> CentreList(const RowPoints& centres) {
  std::vector<Eigen::Vector3f> out(static_cast<std::size_t>(centres.rows()));
  for (Eigen::Index i = 0; i < centres.rows(); ++i)
    out[static_cast<std::size_t>(i)] = centres.row(i).transpose();
  return out;
}

// Each source row's reference rows, best similarity first (lower index on ties).
std::vector<int> RowOrder(const RowMatrixXf& s, Eigen::Index i) {
  std::vector<int> order(static_cast<std::size_t>(s.cols()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return s(i, a) > s(i, b); });
  return order;
}

}  // namespace

std::vector<float> ObjectRadii(const SceneFeatures& f) {
  if (f.object_radii.size() == static_cast<std::size_t>(f.num_objects())) return f.object_radii;
  std::vector<float> radii(static_cast<std::size_t>(f.num_objects()), 0.F);
  if (f.object_centres.rows() != f.num_objects() || f.num_points <= 0 ||
      f.points.rows() != static_cast<Eigen::Index>(f.num_objects()) * f.num_points)
    return radii;
  for (int i = 0; i < f.num_objects(); ++i) {
    const auto block =
        f.points.middleRows(static_cast<Eigen::Index>(i) * f.num_points, f.num_points);
    radii[static_cast<std::size_t>(i)] =
        (block.rowwise() - f.object_centres.row(i)).rowwise().norm().maxCoeff();
  }
  return radii;
}

StatusOr<VerifiedMatching> VerifyNodeMatches(const RowMatrixXf& sim, const RowPoints& src_centres,
                                             const RowPoints& ref_centres,
                                             const MatchVerificationConfig& config,
                                             std::span<const float> src_radii,
                                             std::span<const float> ref_radii) {
  const Eigen::Index n = sim.rows();
  const Eigen::Index m = sim.cols();
  if (config.verify && (src_centres.rows() != n || ref_centres.rows() != m))
    return InvalidArgument(
        "verification: {} x {} similarities but {} source and {} reference centres", n, m,
        src_centres.rows(), ref_centres.rows());
  if (config.candidates < 1) return InvalidArgument("verification: candidates must be >= 1");
  if (!(config.consistency_threshold > 0.F))
    return InvalidArgument("verification: consistency_threshold must be > 0");
  const bool sized = config.size_factor > 0.F;
  if (config.verify && sized &&
      (src_radii.size() != static_cast<std::size_t>(n) ||
       ref_radii.size() != static_cast<std::size_t>(m)))
    return InvalidArgument("verification: size_factor needs a radius per object ({} and {} given)",
                           src_radii.size(), ref_radii.size());
  VerifiedMatching out;
  out.ranking.resize(static_cast<std::size_t>(n));
  std::vector<std::vector<int>> order(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = RowOrder(sim, i);

  if (config.verify && config.known_transform) {
    out.verified = true;
    out.transform = *config.known_transform;
  } else if (config.verify && n > 0 && m > 0) {
    std::vector<CandidateMatch> candidates;
    const int per_source = std::min<int>(config.candidates, static_cast<int>(m));
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int c = 0; c < per_source; ++c) {
        const int j = order[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)];
        candidates.push_back({static_cast<int>(i), j, std::max(0.F, sim(i, j))});
      }
    }
    const std::vector<Eigen::Vector3f> src = CentreList(src_centres);
    const std::vector<Eigen::Vector3f> ref = CentreList(ref_centres);
    SGALIGN_ASSIGN_OR_RETURN(CoarseAlignment coarse,
                             VerifyMatchesGeometrically(src, ref, candidates, config.fit));
    out.verified = coarse.success;
    out.failure_reason = coarse.failure_reason;
    out.consistent_sources = coarse.success ? coarse.consistent_sources : 0;
    if (coarse.success) out.transform = coarse.transform;
  } else if (config.verify) {
    out.failure_reason = "a scene has no kept object";
  }

  const float base = config.consistency_threshold;
  for (Eigen::Index i = 0; i < n; ++i) {
    std::vector<RankedCandidate>& ranked = out.ranking[static_cast<std::size_t>(i)];
    ranked.reserve(static_cast<std::size_t>(m));
    Eigen::Vector3f moved = Eigen::Vector3f::Zero();
    if (out.verified) moved = TransformPoint(out.transform, src_centres.row(i).transpose());
    for (int j : order[static_cast<std::size_t>(i)]) {
      RankedCandidate c{j, sim(i, j), 0.F, false, 0.F};
      if (out.verified) {
        const float r = (moved - ref_centres.row(j).transpose()).norm();
        const float tau =
            sized ? base + config.size_factor * std::max(src_radii[static_cast<std::size_t>(i)],
                                                         ref_radii[static_cast<std::size_t>(j)])
                  : base;
        if (r < tau) {
          const float u = r / tau;
          c.consistent = true;
          c.agreement = 1.F - u * u;
          c.rescored = std::max(0.F, c.score) * c.agreement;
        }
      }
      ranked.push_back(c);
    }
    if (out.verified && config.known_transform) {
      // The fit's count for a given transform: sources with a consistent candidate among their
      // `candidates` most similar.
      const int per_source = std::min<int>(config.candidates, static_cast<int>(m));
      for (int c = 0; c < per_source; ++c) {
        if (ranked[static_cast<std::size_t>(c)].consistent) {
          ++out.consistent_sources;
          break;
        }
      }
    }
    if (out.verified) {
      // The bonus-weighted value; ties keep similarity order (stable sort of that order).
      const auto value = [&](const RankedCandidate& c) {
        return c.score + config.consistency_bonus * c.agreement;  // agreement 0 unless consistent
      };
      std::stable_sort(
          ranked.begin(), ranked.end(),
          [&](const RankedCandidate& a, const RankedCandidate& b) { return value(a) > value(b); });
    }
  }
  return out;
}

void AssignNodeMatches(const RowMatrixXf& sim, AssignmentKind kind, float min_similarity,
                       VerifiedMatching* matching) {
  // Inconsistent pairs are forbidden when verified.
  RowMatrixXf allowed = sim;
  if (matching->verified) {
    for (std::size_t i = 0; i < matching->ranking.size(); ++i) {
      for (const RankedCandidate& c : matching->ranking[i]) {
        if (!c.consistent)
          allowed(static_cast<Eigen::Index>(i), c.ref_row) =
              -std::numeric_limits<float>::infinity();
      }
    }
  }
  switch (kind) {
    case AssignmentKind::kTopK:
      // Each source's first re-ranked candidate (the independent top-1 of the ranking).
      matching->assignment.clear();
      for (std::size_t i = 0; i < matching->ranking.size(); ++i) {
        if (matching->ranking[i].empty()) continue;
        const RankedCandidate& c = matching->ranking[i].front();
        if ((!matching->verified || c.consistent) && std::isfinite(c.score) &&
            c.score > min_similarity)
          matching->assignment.push_back({static_cast<int>(i), c.ref_row, c.score});
      }
      break;
    case AssignmentKind::kMutualNearest:
      matching->assignment = MutualNearestAssignment(allowed, min_similarity);
      break;
    case AssignmentKind::kHungarian:
      matching->assignment = HungarianAssignment(allowed, min_similarity);
      break;
  }
  matching->assignment_consistent.assign(matching->assignment.size(), matching->verified ? 1 : 0);
  matching->unmatched_src_rows = UnassignedRows(matching->assignment, static_cast<int>(sim.rows()));
  matching->unmatched_ref_rows =
      UnassignedColumns(matching->assignment, static_cast<int>(sim.cols()));
}

StatusOr<VerifiedMatching> VerifyAndAssign(const RowMatrixXf& sim, const RowPoints& src_centres,
                                           const RowPoints& ref_centres,
                                           const MatchVerificationConfig& config,
                                           std::span<const float> src_radii,
                                           std::span<const float> ref_radii) {
  SGALIGN_ASSIGN_OR_RETURN(VerifiedMatching out, VerifyNodeMatches(sim, src_centres, ref_centres,
                                                                   config, src_radii, ref_radii));
  AssignNodeMatches(sim, config.assignment, config.min_similarity, &out);
  return out;
}

int ConsistentAssigned(const VerifiedMatching& matching) {
  if (!matching.verified) return 0;
  return static_cast<int>(
      std::count(matching.assignment_consistent.begin(), matching.assignment_consistent.end(), 1));
}

float VerifiedCoverage(const VerifiedMatching& matching, int n_src, int n_ref) {
  const int smaller = std::min(n_src, n_ref);
  if (!matching.verified || smaller <= 0) return 0.F;
  return std::min(1.F,
                  static_cast<float>(ConsistentAssigned(matching)) / static_cast<float>(smaller));
}

bool VerifiedOverlap(const VerifiedMatching& matching, int n_src, int n_ref, int min_consistent,
                     float min_coverage) {
  return matching.verified && ConsistentAssigned(matching) >= min_consistent &&
         VerifiedCoverage(matching, n_src, n_ref) > min_coverage;
}

}  // namespace sgalign

#include "sgalign/geometry/coarse_alignment.h"

#include <algorithm>
#include <array>
#include <optional>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <utility>

#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {
namespace {

struct Consensus {
  int sources = 0;
  double soft = 0.0;
  bool BetterThan(const Consensus& o) const {
    return sources != o.sources ? sources > o.sources : soft > o.soft;
  }
};

// A hypothesis' consensus over the candidates (MSAC-style truncated quadratic, Torr and
// Zisserman 2000): per source object the best max(0, score) * (1 - (r / tau)^2) of its
// candidates with residual r < tau. Score() runs once per plausible minimal sample (thousands a
// call), so the candidates are kept grouped by source in structure-of-arrays form and the
// residuals compared squared: one loop over contiguous floats that the compiler vectorises.
// Score()'s per-candidate loop: value[k] = w[k] * max(0, 1 - r^2 / tau^2) when r^2 < tau^2, else
// -1, with r the residual of candidate k under the transform m (row-major 3x4). Per element and
// without FMA, so every clone gives the same floats; GCC adds an AVX-512 clone chosen at load
// time (16 candidates an instruction instead of 4).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
[[gnu::target_clones("avx512f", "default")]]
#endif
void ConsensusValues(const float* __restrict sx, const float* __restrict sy,
                     const float* __restrict sz, const float* __restrict rx,
                     const float* __restrict ry, const float* __restrict rz,
                     const float* __restrict w, std::size_t n, const float* __restrict m,
                     float tau2, float inv_tau2, float* __restrict value) {
  for (std::size_t k = 0; k < n; ++k) {
    const float dx = m[0] * sx[k] + m[1] * sy[k] + m[2] * sz[k] + m[3] - rx[k];
    const float dy = m[4] * sx[k] + m[5] * sy[k] + m[6] * sz[k] + m[7] - ry[k];
    const float dz = m[8] * sx[k] + m[9] * sy[k] + m[10] * sz[k] + m[11] - rz[k];
    const float r2 = dx * dx + dy * dy + dz * dz;
    const float u = 1.F - r2 * inv_tau2;
    const float v = w[k] * (u > 0.F ? u : 0.F);
    value[k] = r2 < tau2 ? v : -1.F;
  }
}

// Score()'s per-group best: best[g] = max over the K ranks of value[r * groups + g] (values
// are -1 or >= 0, so the order does not matter). An AVX-512 clone as for ConsensusValues.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
[[gnu::target_clones("avx512f", "default")]]
#endif
void GroupBest(const float* __restrict value, std::size_t ranks, std::size_t groups,
               float* __restrict best) {
  for (std::size_t g = 0; g < groups; ++g) best[g] = value[g];
  for (std::size_t r = 1; r < ranks; ++r) {
    const float* __restrict row = value + r * groups;
    for (std::size_t g = 0; g < groups; ++g) best[g] = row[g] > best[g] ? row[g] : best[g];
  }
}

class Scorer {
 public:
  // Groups (source objects) are scored in blocks of kBlock: a hypothesis that cannot reach the
  // best one's count of sources is dropped after the block that shows it (Score's `bound`).
  static constexpr std::size_t kBlock = 16;

  Scorer(std::span<const Eigen::Vector3f> src, std::span<const Eigen::Vector3f> ref,
         std::span<const CandidateMatch> cand, float tau)
      : src_(src), ref_(ref), cand_(cand), tau_(tau), tau2_(tau * tau), inv_tau2_(1.F / (tau * tau)) {
    // Candidates grouped by source index (ascending; each group in candidate order), so
    // consensus counts each source object once. Each block of kBlock groups is laid out
    // rank-major: the r-th candidate of the block's group k at base + r * kBlock + k, groups with
    // fewer candidates (and the last block's missing groups) padded with NaN coordinates (never
    // consistent), so that the best of each group is an elementwise maximum.
    std::map<int, std::vector<int>> by_source;
    for (std::size_t i = 0; i < cand.size(); ++i) by_source[cand[i].src_index].push_back(static_cast<int>(i));
    std::vector<const std::vector<int>*> groups;
    for (const auto& [source, members] : by_source) groups.push_back(&members);
    groups_ = groups.size();
    std::size_t n = 0;
    for (std::size_t first = 0; first < groups_; first += kBlock) {
      Block b{n, 0, std::min(kBlock, groups_ - first)};
      for (std::size_t k = 0; k < b.width; ++k) b.ranks = std::max(b.ranks, groups[first + k]->size());
      n += b.ranks * kBlock;
      blocks_.push_back(b);
    }
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (auto* v : {&sx_, &sy_, &sz_, &rx_, &ry_, &rz_}) v->assign(n, nan);
    weight_.assign(n, 0.F);
    order_.assign(n, -1);
    std::size_t max_block = 0;
    for (const Block& b : blocks_) max_block = std::max(max_block, b.ranks * kBlock);
    value_.resize(max_block);
    best_.resize(kBlock);
    for (std::size_t g = 0; g < groups_; ++g) {
      const std::vector<int>& members = *groups[g];
      for (std::size_t r = 0; r < members.size(); ++r) {
        const std::size_t k = Position(g, r);
        const CandidateMatch& c = cand[static_cast<std::size_t>(members[r])];
        const Eigen::Vector3f& a = src[static_cast<std::size_t>(c.src_index)];
        const Eigen::Vector3f& b = ref[static_cast<std::size_t>(c.ref_index)];
        sx_[k] = a.x();
        sy_[k] = a.y();
        sz_[k] = a.z();
        rx_[k] = b.x();
        ry_[k] = b.y();
        rz_[k] = b.z();
        weight_[k] = std::max(0.F, c.score);
        order_[k] = members[r];
      }
    }
  }

  float Residual(const Eigen::Matrix4f& t, int i) const {
    const auto& c = cand_[static_cast<std::size_t>(i)];
    return (TransformPoint(t, src_[static_cast<std::size_t>(c.src_index)]) -
            ref_[static_cast<std::size_t>(c.ref_index)])
        .norm();
  }
  float Weight(float r) const {
    const float u = r / tau_;
    return u < 1.F ? 1.F - u * u : 0.F;
  }

  // The consensus of `t`, or sources = -1 once it cannot reach `bound` sources (the best
  // hypothesis' count: a hypothesis with fewer never replaces it). Groups are summed in the same
  // order whether or not a bound is given, so a hypothesis scored in full gets the same value.
  Consensus Score(const Eigen::Matrix4f& t, int bound = 0) const {
    const float m[12] = {t(0, 0), t(0, 1), t(0, 2), t(0, 3), t(1, 0), t(1, 1),
                         t(1, 2), t(1, 3), t(2, 0), t(2, 1), t(2, 2), t(2, 3)};
    Consensus c;
    std::size_t remaining = groups_;
    for (const Block& b : blocks_) {
      const std::size_t n = b.ranks * kBlock;
      ConsensusValues(sx_.data() + b.base, sy_.data() + b.base, sz_.data() + b.base,
                      rx_.data() + b.base, ry_.data() + b.base, rz_.data() + b.base,
                      weight_.data() + b.base, n, m, tau2_, inv_tau2_, value_.data());
      GroupBest(value_.data(), b.ranks, kBlock, best_.data());
      for (std::size_t k = 0; k < b.width; ++k) {
        if (best_[k] >= 0.F) {
          ++c.sources;
          c.soft += static_cast<double>(best_[k]);
        }
      }
      remaining -= b.width;
      if (c.sources + static_cast<int>(remaining) < bound) return Consensus{-1, 0.0};
    }
    return c;
  }

  // For each source with a consistent candidate, the candidate with the smallest residual.
  std::vector<int> ClosestConsistent(const Eigen::Matrix4f& t) const {
    std::vector<int> out;
    for (std::size_t g = 0; g < groups_; ++g) {
      int best = -1;
      float best_r = tau_;
      for (std::size_t r = 0; r < blocks_[g / kBlock].ranks; ++r) {
        const int i = order_[Position(g, r)];
        if (i < 0) continue;
        const float residual = Residual(t, i);
        if (residual < best_r) {
          best_r = residual;
          best = i;
        }
      }
      if (best >= 0) out.push_back(best);
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  const CandidateMatch& operator[](int i) const { return cand_[static_cast<std::size_t>(i)]; }
  const Eigen::Vector3f& Src(int i) const { return src_[static_cast<std::size_t>(cand_[static_cast<std::size_t>(i)].src_index)]; }
  const Eigen::Vector3f& Ref(int i) const { return ref_[static_cast<std::size_t>(cand_[static_cast<std::size_t>(i)].ref_index)]; }

 private:
  std::span<const Eigen::Vector3f> src_, ref_;
  std::span<const CandidateMatch> cand_;
  float tau_;
  float tau2_;
  float inv_tau2_;
  struct Block {
    std::size_t base = 0;   // its first position
    std::size_t ranks = 0;  // the most candidates of one of its groups
    std::size_t width = 0;  // its groups (kBlock but in the last block)
  };
  std::size_t Position(std::size_t group, std::size_t rank) const {
    return blocks_[group / kBlock].base + rank * kBlock + group % kBlock;
  }

  std::size_t groups_ = 0;  // source objects with candidates
  std::vector<Block> blocks_;
  std::vector<int> order_;  // position -> candidate index (-1: padding)
  std::vector<float> sx_, sy_, sz_, rx_, ry_, rz_, weight_;  // by position
  // Score()'s scratch (one Scorer per call): one block's positions, its groups.
  mutable std::vector<float> value_;
  mutable std::vector<float> best_;
};

// FitYawTranslation (rigid_transform.h) of a 2-match sample, the verification's minimal sample:
// the same arithmetic in the same order (centroids summed in double from zero, the sums of the
// horizontal dot and cross products, the rotation's cosine and sine from their norm), written
// out so that it inlines into the sample loop instead of two centroid calls and two span loops.
std::optional<Eigen::Matrix4f> FitYawTwo(const Eigen::Vector3f& a0, const Eigen::Vector3f& a1,
                                         const Eigen::Vector3f& b0, const Eigen::Vector3f& b1) {
  const auto centroid = [](const Eigen::Vector3f& p, const Eigen::Vector3f& q) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    sum += p.cast<double>();
    sum += q.cast<double>();
    return (sum / 2.0).cast<float>().cast<double>().eval();
  };
  const Eigen::Vector3d cs = centroid(a0, a1);
  const Eigen::Vector3d cr = centroid(b0, b1);
  double sum_dot = 0.0;
  double sum_cross = 0.0;
  for (const auto& [a, b] : {std::pair{&a0, &b0}, std::pair{&a1, &b1}}) {
    const Eigen::Vector3d p = a->cast<double>() - cs;
    const Eigen::Vector3d q = b->cast<double>() - cr;
    sum_dot += p.x() * q.x() + p.y() * q.y();
    sum_cross += p.x() * q.y() - p.y() * q.x();
  }
  if (std::abs(sum_dot) + std::abs(sum_cross) < 1e-12) return std::nullopt;
  const double norm = std::sqrt(sum_dot * sum_dot + sum_cross * sum_cross);
  const double c = sum_dot / norm;
  const double sn = sum_cross / norm;
  Eigen::Matrix3d r;
  r << c, -sn, 0.0, sn, c, 0.0, 0.0, 0.0, 1.0;
  const Eigen::Vector3d t = cr - r * cs;
  Eigen::Matrix4f out = Eigen::Matrix4f::Identity();
  out.topLeftCorner<3, 3>() = r.cast<float>();
  out.topRightCorner<3, 1>() = t.cast<float>();
  return out;
}

std::optional<Eigen::Matrix4f> FitModel(const Scorer& s, std::span<const int> idx, CoarseModel model) {
  if (model == CoarseModel::kYawTranslation && idx.size() == 2) {
    return FitYawTwo(s.Src(idx[0]), s.Src(idx[1]), s.Ref(idx[0]), s.Ref(idx[1]));
  }
  // Minimal samples (thousands a call) on the stack; refinement's supports in vectors.
  constexpr std::size_t kMinimal = 3;
  std::array<Eigen::Vector3f, kMinimal> a_minimal;
  std::array<Eigen::Vector3f, kMinimal> b_minimal;
  std::vector<Eigen::Vector3f> a_support;
  std::vector<Eigen::Vector3f> b_support;
  std::span<Eigen::Vector3f> a(a_minimal.data(), std::min(idx.size(), kMinimal));
  std::span<Eigen::Vector3f> b(b_minimal.data(), a.size());
  if (idx.size() > kMinimal) {
    a_support.resize(idx.size());
    b_support.resize(idx.size());
    a = a_support;
    b = b_support;
  }
  for (std::size_t k = 0; k < idx.size(); ++k) {
    a[k] = s.Src(idx[k]);
    b[k] = s.Ref(idx[k]);
  }
  return model == CoarseModel::kYawTranslation ? FitYawTranslation(a, b) : FitRigidTransform(a, b);
}

// Minimal-sample pre-rejection: distinct objects, rigid-consistent distances, enough separation.
bool SampleIsPlausible(const Scorer& s, std::span<const int> idx, const VerificationConfig& cfg) {
  const float slack = 2.F * cfg.inlier_threshold;
  for (std::size_t x = 0; x < idx.size(); ++x) {
    for (std::size_t y = x + 1; y < idx.size(); ++y) {
      if (s[idx[x]].src_index == s[idx[y]].src_index || s[idx[x]].ref_index == s[idx[y]].ref_index)
        return false;
      const Eigen::Vector3f ds = s.Src(idx[x]) - s.Src(idx[y]);
      const Eigen::Vector3f dr = s.Ref(idx[x]) - s.Ref(idx[y]);
      if (cfg.model == CoarseModel::kYawTranslation) {
        const float hs = ds.head<2>().norm();
        const float hr = dr.head<2>().norm();
        if (hs < cfg.min_sample_separation || std::abs(hs - hr) >= slack ||
            std::abs(ds.z() - dr.z()) >= slack)
          return false;
      } else {
        if (ds.norm() < cfg.min_sample_separation || std::abs(ds.norm() - dr.norm()) >= slack)
          return false;
      }
    }
  }
  return true;
}

// PairPreTest's loop: plausible[b] for every b in (a, n). Branch-free (& rather than &&) so that
// it vectorises; the same comparisons as SampleIsPlausible, and an AVX-512 clone as for
// ConsensusValues.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
[[gnu::target_clones("avx512f", "default")]]
#endif
void PlausibleSecondMatches(const float* __restrict sx, const float* __restrict sy,
                            const float* __restrict sz, const float* __restrict rx,
                            const float* __restrict ry, const float* __restrict rz,
                            const int* __restrict si, const int* __restrict ri, std::size_t a,
                            std::size_t n, float slack, float min_separation,
                            char* __restrict plausible) {
  const float ax = sx[a], ay = sy[a], az = sz[a];
  const float bx = rx[a], by = ry[a], bz = rz[a];
  const int as = si[a], ar = ri[a];
  for (std::size_t b = a + 1; b < n; ++b) {
    const float dsx = ax - sx[b], dsy = ay - sy[b], dsz = az - sz[b];
    const float drx = bx - rx[b], dry = by - ry[b], drz = bz - rz[b];
    const float hs = std::sqrt(dsx * dsx + dsy * dsy);
    const float hr = std::sqrt(drx * drx + dry * dry);
    const int distinct = static_cast<int>(si[b] != as) & static_cast<int>(ri[b] != ar);
    const int rigid = static_cast<int>(std::abs(hs - hr) < slack) &
                      static_cast<int>(std::abs(dsz - drz) < slack);
    plausible[b] = static_cast<char>(distinct & rigid & static_cast<int>(!(hs < min_separation)));
  }
}

// SampleIsPlausible for the 4-DoF model's 2-match samples (a, b) of every b > a, in one loop
// over contiguous coordinates (PlausibleSecondMatches): plausible[b] = 1 when (a, b) passes. The
// same tests and arithmetic, so the same samples pass.
class PairPreTest {
 public:
  PairPreTest(const Scorer& s, std::int64_t n, const VerificationConfig& cfg)
      : slack_(2.F * cfg.inlier_threshold), min_separation_(cfg.min_sample_separation) {
    const auto size = static_cast<std::size_t>(n);
    for (auto* v : {&sx_, &sy_, &sz_, &rx_, &ry_, &rz_}) v->resize(size);
    src_index_.resize(size);
    ref_index_.resize(size);
    plausible_.resize(size);
    for (std::size_t i = 0; i < size; ++i) {
      const int c = static_cast<int>(i);
      sx_[i] = s.Src(c).x();
      sy_[i] = s.Src(c).y();
      sz_[i] = s.Src(c).z();
      rx_[i] = s.Ref(c).x();
      ry_[i] = s.Ref(c).y();
      rz_[i] = s.Ref(c).z();
      src_index_[i] = s[c].src_index;
      ref_index_[i] = s[c].ref_index;
    }
  }

  const std::vector<char>& With(int a) {
    const auto ua = static_cast<std::size_t>(a);
    PlausibleSecondMatches(sx_.data(), sy_.data(), sz_.data(), rx_.data(), ry_.data(), rz_.data(),
                           src_index_.data(), ref_index_.data(), ua, sx_.size(), slack_,
                           min_separation_, plausible_.data());
    return plausible_;
  }

 private:
  float slack_;
  float min_separation_;
  std::vector<float> sx_, sy_, sz_, rx_, ry_, rz_;
  std::vector<int> src_index_, ref_index_;
  std::vector<char> plausible_;
};

}  // namespace

std::vector<Eigen::Vector3f> ObjectCentroids(const SceneGraph& scene) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(scene.objects.size());
  for (const auto& o : scene.objects) out.push_back(Centroid(o.points.xyz));
  return out;
}

StatusOr<CoarseAlignment> VerifyMatchesGeometrically(
    std::span<const Eigen::Vector3f> src_centres, std::span<const Eigen::Vector3f> ref_centres,
    std::span<const CandidateMatch> candidates, const VerificationConfig& config) {
  if (!(config.inlier_threshold > 0.F) || !std::isfinite(config.inlier_threshold))
    return InvalidArgument("verification: inlier_threshold must be > 0 (got {})", config.inlier_threshold);
  if (!(config.confidence > 0.0 && config.confidence < 1.0))
    return InvalidArgument("verification: confidence must be in (0, 1) (got {})", config.confidence);
  for (std::size_t i = 0; i < src_centres.size(); ++i)
    if (!src_centres[i].allFinite()) return InvalidArgument("verification: source centre {} is not finite", i);
  for (std::size_t i = 0; i < ref_centres.size(); ++i)
    if (!ref_centres[i].allFinite()) return InvalidArgument("verification: reference centre {} is not finite", i);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const auto& c = candidates[i];
    if (c.src_index < 0 || static_cast<std::size_t>(c.src_index) >= src_centres.size())
      return InvalidArgument("verification: candidate {} has source index {} outside [0, {})", i,
                             c.src_index, src_centres.size());
    if (c.ref_index < 0 || static_cast<std::size_t>(c.ref_index) >= ref_centres.size())
      return InvalidArgument("verification: candidate {} has reference index {} outside [0, {})", i,
                             c.ref_index, ref_centres.size());
  }

  CoarseAlignment out;
  out.residuals.assign(candidates.size(), std::numeric_limits<float>::infinity());
  out.rescored.assign(candidates.size(), 0.F);
  const int sample_size = config.model == CoarseModel::kYawTranslation ? 2 : 3;
  const auto n = static_cast<std::int64_t>(candidates.size());
  if (n < sample_size) {
    out.failure_reason = "too few candidate matches (" + std::to_string(n) + ") for a " +
                         std::to_string(sample_size) + "-match sample";
    return out;
  }
  const Scorer scorer(src_centres, ref_centres, candidates, config.inlier_threshold);

  Consensus best;
  std::optional<Eigen::Matrix4f> best_t;
  const auto consider_plausible = [&](std::span<const int> idx) {
    const auto t = FitModel(scorer, idx, config.model);
    if (!t) return;
    const Consensus c = scorer.Score(*t, best_t ? best.sources : 0);
    if (!best_t || c.BetterThan(best)) {
      best = c;
      best_t = *t;
    }
  };
  const auto consider = [&](std::span<const int> idx) {
    if (SampleIsPlausible(scorer, idx, config)) consider_plausible(idx);
  };

  const std::int64_t exhaustive = sample_size == 2 ? n * (n - 1) / 2 : n * (n - 1) * (n - 2) / 6;
  if (exhaustive <= config.max_exhaustive_samples && sample_size == 2) {
    PairPreTest pre_test(scorer, n, config);
    std::array<int, 2> idx{};
    for (int a = 0; a < n; ++a) {
      const std::vector<char>& plausible = pre_test.With(a);
      for (int b = a + 1; b < n; ++b) {
        if (!plausible[static_cast<std::size_t>(b)]) continue;
        idx = {a, b};
        consider_plausible(idx);
      }
    }
  } else if (exhaustive <= config.max_exhaustive_samples) {
    std::array<int, 3> idx{};
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        for (int c = b + 1; c < n; ++c) {
          idx = {a, b, c};
          consider(idx);
        }
  } else {
    std::mt19937_64 rng(config.seed);
    const auto pick = [&](std::int64_t range) {
      const std::uint64_t r = static_cast<std::uint64_t>(range);
      const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() -
                                  std::numeric_limits<std::uint64_t>::max() % r;
      std::uint64_t x = rng();
      while (x >= limit) x = rng();
      return static_cast<int>(x % r);
    };
    // The fraction of correct candidates is at least (consistent sources) / (candidates): with
    // several candidates per source, sources / n_sources would overestimate it by that factor
    // and stop the sampling too early.
    std::int64_t needed = config.max_iterations;
    for (std::int64_t it = 0; it < needed; ++it) {
      std::array<int, 3> idx{};
      for (int k = 0; k < sample_size; ++k) idx[static_cast<std::size_t>(k)] = pick(n);
      consider(std::span<const int>(idx.data(), static_cast<std::size_t>(sample_size)));
      if (best_t) {
        const double w = std::min(1.0, best.sources / static_cast<double>(n));
        const double ws = std::pow(w, sample_size);
        if (ws >= 1.0) break;
        if (ws > 0.0) {
          const double k = std::log(1.0 - config.confidence) / std::log(1.0 - ws);
          if (std::isfinite(k)) needed = std::min<std::int64_t>(needed, static_cast<std::int64_t>(std::ceil(k)));
        }
      }
    }
  }
  if (!best_t) {
    out.failure_reason = "no plausible minimal sample among " + std::to_string(n) +
                         " candidate matches (centres too close together or inconsistent)";
    return out;
  }

  // Least-squares refit on the closest consistent candidate of every consistent source.
  Eigen::Matrix4f t = *best_t;
  std::vector<int> support = scorer.ClosestConsistent(t);
  for (int round = 0; round < config.refinement_rounds; ++round) {
    if (static_cast<int>(support.size()) < sample_size) break;
    const auto refit = FitModel(scorer, support, config.model);
    if (!refit) break;
    const Consensus c = scorer.Score(*refit, best.sources);
    if (best.BetterThan(c)) break;
    auto next = scorer.ClosestConsistent(*refit);
    const bool same = next == support;
    t = *refit;
    best = c;
    support = std::move(next);
    if (same) break;
  }

  for (int i = 0; i < n; ++i) {
    const float r = scorer.Residual(t, i);
    out.residuals[static_cast<std::size_t>(i)] = r;
    if (r < config.inlier_threshold) {
      out.consistent.push_back(i);
      out.rescored[static_cast<std::size_t>(i)] = std::max(0.F, candidates[static_cast<std::size_t>(i)].score) * scorer.Weight(r);
    }
  }
  out.consistent_sources = best.sources;
  out.score = static_cast<float>(best.soft);
  if (best.sources < config.min_consistent) {
    // Residuals and consistency stay for diagnosis; the transform is not to be used.
    out.failure_reason = "only " + std::to_string(best.sources) + " source objects consistent with the best hypothesis (need " +
                         std::to_string(config.min_consistent) + ")";
    return out;
  }
  out.transform = t;
  out.success = true;
  return out;
}

}  // namespace sgalign

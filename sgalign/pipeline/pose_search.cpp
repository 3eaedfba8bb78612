#include "sgalign/pipeline/pose_search.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numeric>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/object_icp.h"

namespace sgalign {
namespace {

// The consistent assigned pairs (source row, reference row), ascending by source row.
std::vector<std::pair<int, int>> ConsistentPairs(const VerifiedMatching& matching) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t a = 0; a < matching.assignment.size(); ++a) {
    if (matching.assignment_consistent[a] != 0) {
      out.emplace_back(matching.assignment[a].src_row, matching.assignment[a].ref_row);
    }
  }
  return out;
}

// Every `stride`-th sample of object `row` (stride 1: all of them).
std::vector<Eigen::Vector3f> ObjectSamples(const SceneFeatures& f, int row, int stride) {
  std::vector<Eigen::Vector3f> out;
  const Eigen::Index first = static_cast<Eigen::Index>(row) * f.num_points;
  for (int k = 0; k < f.num_points; k += stride) out.emplace_back(f.points.row(first + k));
  return out;
}

// What every hypothesis needs of the two scenes, computed once.
struct SearchContext {
  const PoseSearchInput& input;
  const SimilarityUnderPose& similarity;
  const PoseSearchConfig& config;
  ObjectIcpConfig icp;
  float tau = 0.F;
  int stride = 1;  // of the source samples
  std::vector<float> src_radii;
  std::vector<float> ref_radii;
  // Every object's points, built on first use: the source's samples (every `stride`-th; for the
  // screening, every config.screening_stride-th of those), the reference's clouds (all samples,
  // kd-tree and normals). Not thread-safe: one search's own.
  mutable std::vector<std::optional<std::vector<Eigen::Vector3f>>> src_samples = {};
  mutable std::vector<std::optional<std::vector<Eigen::Vector3f>>> src_screening = {};
  mutable std::vector<std::shared_ptr<const ObjectCloud>> ref_clouds = {};
};

const std::vector<Eigen::Vector3f>& SourceSamples(const SearchContext& ctx, int row,
                                                  bool screening = false) {
  auto& cached = (screening ? ctx.src_screening : ctx.src_samples)[static_cast<std::size_t>(row)];
  if (!cached) {
    cached = ObjectSamples(ctx.input.source, row,
                           ctx.stride * (screening ? ctx.config.screening_stride : 1));
  }
  return *cached;
}

const std::shared_ptr<const ObjectCloud>& ReferenceCloud(const SearchContext& ctx, int row) {
  auto& cached = ctx.ref_clouds[static_cast<std::size_t>(row)];
  if (!cached)
    cached = std::make_shared<const ObjectCloud>(ObjectSamples(ctx.input.reference, row, 1));
  return cached;
}

// The matched pairs' points, each weighted by its pose-free similarity (negative as 0).
MatchedObjectSet PairSet(const SearchContext& ctx, const std::vector<std::pair<int, int>>& pairs,
                         bool screening = false) {
  std::vector<MatchedObjectSet::SharedPair> out;
  for (const auto& [s, r] : pairs) {
    out.push_back({SourceSamples(ctx, s, screening), ReferenceCloud(ctx, r),
                   std::max(0.F, ctx.input.first_pass_similarity(s, r))});
  }
  return MatchedObjectSet(std::move(out));
}

// A matching under a pose and the similarities it ranks by.
struct Assigned {
  VerifiedMatching matching;
  RowMatrixXf similarity;
};

// `similarity`: the one to use instead of the context's (null: the context's).
StatusOr<Assigned> AssignUnder(const SearchContext& ctx, const Eigen::Matrix4f& pose,
                               const SimilarityUnderPose& similarity = nullptr) {
  Assigned out;
  SGALIGN_ASSIGN_OR_RETURN(out.similarity, similarity ? similarity(pose) : ctx.similarity(pose));
  MatchVerificationConfig c = ctx.input.verification;
  c.verify = true;
  c.known_transform = pose;
  SGALIGN_ASSIGN_OR_RETURN(
      out.matching,
      VerifyAndAssign(out.similarity, ctx.input.source.object_centres,
                      ctx.input.reference.object_centres, c, ctx.src_radii, ctx.ref_radii));
  return out;
}

bool Enough(const SearchContext& ctx, const VerifiedMatching& m) {
  return ConsistentAssigned(m) >= ctx.input.verification.fit.min_consistent;
}

// Assignment-pose alternations per hypothesis at most; most stop earlier, when their consistent
// pairs stop changing. Once a setting: on validation 1 and 3 were within the interval of 5
// (docs/tune/sgalign-inv-pose-search.md).
constexpr int kMaxRounds = 5;

// One hypothesis: assignment and pose alternated until the consistent pairs stop changing.
// `agreements`, when not null: PoseScore's per-pair agreements of the final pairs.
StatusOr<std::optional<Assigned>> Alternate(const SearchContext& ctx, PoseHypothesis* h,
                                            std::vector<float>* agreements = nullptr) {
  SGALIGN_ASSIGN_OR_RETURN(Assigned current, AssignUnder(ctx, h->start));
  h->transform = h->start;
  if (!Enough(ctx, current.matching)) return std::optional<Assigned>();
  h->feasible = true;
  std::vector<std::pair<int, int>> pairs = ConsistentPairs(current.matching);
  // A frame the request says is shared is exact: ICP would only move it off by the bias of
  // partial views, so it is judged as given.
  const int rounds = h->origin == PoseOrigin::kSharedFrame ? 0 : kMaxRounds;
  for (int round = 0; round < rounds; ++round) {
    const Eigen::Matrix4f pose = RefineObjectIcp(PairSet(ctx, pairs), h->transform, ctx.icp);
    SGALIGN_ASSIGN_OR_RETURN(Assigned next, AssignUnder(ctx, pose));
    if (!Enough(ctx, next.matching)) break;  // the new pose lost the pairs: keep the last one
    ++h->rounds;
    std::vector<std::pair<int, int>> next_pairs = ConsistentPairs(next.matching);
    const bool same = next_pairs == pairs;
    current = std::move(next);
    h->transform = pose;
    pairs = std::move(next_pairs);
    if (same) break;
  }
  h->consistent_pairs = static_cast<int>(pairs.size());
  h->score = PoseScore(PairSet(ctx, pairs), h->transform, ctx.tau, agreements);
  return std::optional<Assigned>(std::move(current));
}

// Each source's `candidates` most similar references (first pass), the same for every start.
std::vector<std::vector<int>> TopCandidates(const SearchContext& ctx) {
  const RowMatrixXf& sim = ctx.input.first_pass_similarity;
  const int k = std::min<int>(ctx.input.verification.candidates, static_cast<int>(sim.cols()));
  std::vector<std::vector<int>> top(static_cast<std::size_t>(sim.rows()));
  for (Eigen::Index i = 0; i < sim.rows(); ++i) {
    std::vector<int>& t = top[static_cast<std::size_t>(i)];
    t.resize(static_cast<std::size_t>(sim.cols()));
    std::iota(t.begin(), t.end(), 0);
    std::partial_sort(t.begin(), t.begin() + k, t.end(),
                      [&](int a, int b) { return sim(i, a) > sim(i, b); });
    t.resize(static_cast<std::size_t>(k));
  }
  return top;
}

// The translation that, with `rotation`, lays the most sources onto one of their candidates
// (`top`) within the fit's inlier threshold: a vote over every candidate's offset, refined as the
// mean offset of its supporters.
Eigen::Vector3f VotedTranslation(const SearchContext& ctx, const std::vector<std::vector<int>>& top,
                                 const Eigen::Matrix3f& rotation) {
  const RowPoints& sc = ctx.input.source.object_centres;
  const RowPoints& rc = ctx.input.reference.object_centres;
  const auto offset = [&](std::size_t i, int j) -> Eigen::Vector3f {
    return rc.row(j).transpose() - rotation * sc.row(static_cast<Eigen::Index>(i)).transpose();
  };
  const float r = ctx.input.verification.fit.inlier_threshold;
  // Per source, its candidate offset nearest `t` within the threshold; their count and mean.
  const auto support = [&](const Eigen::Vector3f& t) -> std::pair<int, Eigen::Vector3f> {
    std::pair<int, Eigen::Vector3f> out{0, Eigen::Vector3f::Zero()};
    for (std::size_t i = 0; i < top.size(); ++i) {
      float best = r * r;
      std::optional<Eigen::Vector3f> at;
      for (int j : top[i]) {
        const Eigen::Vector3f o = offset(i, j);
        if (const float d2 = (o - t).squaredNorm(); d2 < best) {
          best = d2;
          at = o;
        }
      }
      if (at) out = {out.first + 1, out.second + *at};
    }
    if (out.first > 0) out.second /= static_cast<float>(out.first);
    return out;
  };
  std::pair<int, Eigen::Vector3f> best{-1, Eigen::Vector3f::Zero()};
  for (std::size_t i = 0; i < top.size(); ++i) {
    for (int j : top[i]) {
      const Eigen::Vector3f t = offset(i, j);
      if (const int n = support(t).first; n > best.first) best = {n, t};
    }
  }
  const auto [n, mean] = support(best.second);
  return n > 0 ? mean : best.second;
}

// The starts: the centre fit and its alternatives, each also at the other yaws of the grid
// (with the translation most candidate centres vote for). A first pass that did not verify has
// no centre fit: the scenes' own frames stand in for it, and the grid turns them.
StatusOr<std::vector<PoseHypothesis>> Starts(const SearchContext& ctx) {
  std::vector<PoseHypothesis> out;
  out.push_back({PoseOrigin::kCentreFit, ctx.input.first_pass.verified
                                             ? ctx.input.first_pass.transform
                                             : Eigen::Matrix4f::Identity()});
  RowMatrixXf masked = ctx.input.first_pass_similarity;
  const VerifiedMatching* explained = &ctx.input.first_pass;
  VerifiedMatching alternative;
  MatchVerificationConfig fit = ctx.input.verification;
  fit.verify = true;
  fit.known_transform.reset();
  for (int a = 1; a < ctx.config.hypotheses; ++a) {
    for (std::size_t i = 0; i < explained->ranking.size(); ++i) {
      for (const RankedCandidate& c : explained->ranking[i]) {
        if (c.consistent) masked(static_cast<Eigen::Index>(i), c.ref_row) = -1.F;
      }
    }
    SGALIGN_ASSIGN_OR_RETURN(alternative, VerifyNodeMatches(masked, ctx.input.source.object_centres,
                                                            ctx.input.reference.object_centres, fit,
                                                            ctx.src_radii, ctx.ref_radii));
    if (!alternative.verified) break;
    out.push_back({PoseOrigin::kAlternative, alternative.transform});
    explained = &alternative;
  }
  const std::size_t fits = out.size();
  const std::vector<std::vector<int>> top = TopCandidates(ctx);
  for (std::size_t f = 0; f < fits; ++f) {
    for (int step = 1; step < ctx.config.yaw_steps; ++step) {
      const float yaw = 2.F * static_cast<float>(M_PI) * static_cast<float>(step) /
                        static_cast<float>(ctx.config.yaw_steps);
      const Eigen::Matrix3f r =
          Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix() *
          out[f].start.topLeftCorner<3, 3>();
      Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
      t.topLeftCorner<3, 3>() = r;
      t.topRightCorner<3, 1>() = VotedTranslation(ctx, top, r);
      out.push_back({PoseOrigin::kTurned, t});
    }
  }
  return out;
}

// A start judged without the model: the assignment under it on the first pass's similarities,
// ICP on its consistent pairs (the screening's samples), the score of the pairs under the
// refined pose. Infeasible starts, and those that cannot score above `floor`, score -1.
StatusOr<float> Screen(const SearchContext& ctx, PoseHypothesis* h, float floor) {
  const SimilarityUnderPose fixed = [&](const Eigen::Matrix4f&) -> StatusOr<RowMatrixXf> {
    return ctx.input.first_pass_similarity;
  };
  SGALIGN_ASSIGN_OR_RETURN(const Assigned at, AssignUnder(ctx, h->start, fixed));
  if (!Enough(ctx, at.matching)) return -1.F;
  const MatchedObjectSet set = PairSet(ctx, ConsistentPairs(at.matching), /*screening=*/true);
  if (MaxPoseScore(set) <= floor) return -1.F;  // cannot pass it: not refined
  h->start = RefineObjectIcp(set, h->start, ctx.icp);
  return PoseScore(set, h->start, ctx.tau);
}

// The starts that go on to the alternation, appended to `out`: the `hypotheses` best screened.
Status Screened(const SearchContext& ctx, std::vector<PoseHypothesis>* out) {
  SGALIGN_ASSIGN_OR_RETURN(std::vector<PoseHypothesis> starts, Starts(ctx));
  // The k best so far (score, start), by score, the earlier start first of equal scores: a
  // later start must pass the last to go on.
  const auto k = static_cast<std::size_t>(ctx.config.hypotheses);
  std::vector<std::pair<float, std::size_t>> best;
  for (std::size_t h = 0; h < starts.size(); ++h) {
    const float floor = best.size() < k ? -1.F : best.back().first;
    SGALIGN_ASSIGN_OR_RETURN(const float score, Screen(ctx, &starts[h], floor));
    if (score < 0.F) continue;
    best.insert(std::upper_bound(best.begin(), best.end(), score,
                                 [](float v, const auto& b) { return v > b.first; }),
                {score, h});
    if (best.size() > k) best.pop_back();
  }
  if (best.empty()) best.emplace_back(0.F, 0);  // the centre fit, to report it
  for (const auto& [score, h] : best) out->push_back(starts[h]);
  return Status::Ok();
}

// The request's frame is borne out by the points when at least kFramePairs of its consistent
// assigned pairs lay their points onto each other with PointAgreement >= kFrameAgreement: two
// pairs are the fewest that fix a pose about gravity. The consistency of the centres alone is
// no evidence, as a frame-aware model pairs objects by place under any pose. Chosen on
// validation (docs/results-notes.md, "The shared frame"; ground-truth and predicted graphs,
// every modality set): the rule holds for 99.3 % of the same-frame pairs and for 8 of 2,132
// moved pairs told that they share a frame (at 3 pairs and 0.1: 98.8 % and 14; at 3 and 0.25:
// 97.3 % and none).
constexpr int kFramePairs = 2;
constexpr float kFrameAgreement = 0.25F;

// Letting the score choose between a supported frame and the screened starts kept another pose
// in 29 of 552 same-frame validation pairs of predicted graphs, at 0.003 MRR. `agreements`: the
// frame's consistent pairs' (Alternate, judged as given).
bool FrameSupported(std::span<const float> agreements) {
  return std::count_if(agreements.begin(), agreements.end(),
                       [](float a) { return a >= kFrameAgreement; }) >= kFramePairs;
}

// The chosen matching's ranking with the consistency bonus from the points: a consistent
// candidate's agreement is PointAgreement of the source object's samples with its points.
void RankByPoints(const SearchContext& ctx, VerifiedMatching* matching) {
  const float bonus = ctx.input.verification.consistency_bonus;
  for (std::size_t i = 0; i < matching->ranking.size(); ++i) {
    const std::vector<Eigen::Vector3f>& samples = SourceSamples(ctx, static_cast<int>(i));
    std::vector<RankedCandidate>& ranked = matching->ranking[i];
    for (RankedCandidate& c : ranked) {
      if (!c.consistent) continue;
      c.agreement = PointAgreement(samples, ReferenceCloud(ctx, c.ref_row)->tree(),
                                   matching->transform, ctx.tau);
      c.rescored = std::max(0.F, c.score) * c.agreement;
    }
    std::stable_sort(ranked.begin(), ranked.end(),
                     [&](const RankedCandidate& a, const RankedCandidate& b) {
                       return a.score + bonus * a.agreement > b.score + bonus * b.agreement;
                     });
  }
}

// Hypothesis h's assignment becomes the answer when it is feasible and outscores the kept one.
void KeepIfBetter(std::size_t h, std::optional<Assigned> assigned, PoseSearchResult* out) {
  if (!assigned || (out->found && out->hypotheses[h].score <= out->score)) return;
  out->found = true;
  out->chosen = static_cast<int>(h);
  out->score = out->hypotheses[h].score;
  out->matching = std::move(assigned->matching);
  out->similarity = std::move(assigned->similarity);
}

}  // namespace

std::string_view PoseOriginName(PoseOrigin origin) {
  static constexpr std::array<std::string_view, 4> kNames = {"centre_fit", "alternative", "turned",
                                                             "shared_frame"};
  return kNames[static_cast<std::size_t>(origin)];
}

StatusOr<PoseSearchResult> SearchPose(const PoseSearchInput& input,
                                      const SimilarityUnderPose& similarity,
                                      const PoseSearchConfig& config) {
  SGALIGN_RETURN_IF_ERROR(ValidatePoseSearchConfig(config));
  const RowMatrixXf& sim = input.first_pass_similarity;
  if (sim.rows() != input.source.num_objects() || sim.cols() != input.reference.num_objects()) {
    return InvalidArgument("pose search: {} x {} similarities for scenes of {} and {} objects",
                           sim.rows(), sim.cols(), input.source.num_objects(),
                           input.reference.num_objects());
  }
  const float middle = std::sqrt(config.coarse_distance * config.fine_distance);
  const bool sized = input.verification.size_factor > 0.F;
  const SearchContext ctx{input,
                          similarity,
                          config,
                          {{config.coarse_distance, middle, config.fine_distance},
                           ObjectIcpConfig{}.iterations,
                           config.max_tilt},
                          2.F * config.fine_distance,
                          std::max(1, input.source.num_points / config.points_per_object),
                          sized ? ObjectRadii(input.source) : std::vector<float>{},
                          sized ? ObjectRadii(input.reference) : std::vector<float>{}};
  ctx.src_samples.resize(static_cast<std::size_t>(input.source.num_objects()));
  ctx.src_screening.resize(static_cast<std::size_t>(input.source.num_objects()));
  ctx.ref_clouds.resize(static_cast<std::size_t>(input.reference.num_objects()));
  PoseSearchResult out;
  // The frame the request says is shared is the pose where the points bear it out
  // (FrameSupported); elsewhere it is one more hypothesis beside the screened starts.
  bool supported = false;
  if (input.shared_frame) {
    out.hypotheses.push_back({PoseOrigin::kSharedFrame});
    std::vector<float> agreements;
    SGALIGN_ASSIGN_OR_RETURN(std::optional<Assigned> frame,
                             Alternate(ctx, &out.hypotheses[0], &agreements));
    supported = frame && FrameSupported(agreements);
    out.frame_supported = supported;
    KeepIfBetter(0, std::move(frame), &out);
  }
  if (!supported) {
    const std::size_t first = out.hypotheses.size();
    SGALIGN_RETURN_IF_ERROR(Screened(ctx, &out.hypotheses));
    for (std::size_t h = first; h < out.hypotheses.size(); ++h) {
      SGALIGN_ASSIGN_OR_RETURN(std::optional<Assigned> assigned,
                               Alternate(ctx, &out.hypotheses[h]));
      KeepIfBetter(h, std::move(assigned), &out);
    }
  }
  if (out.found) {
    RankByPoints(ctx, &out.matching);
    // kTopK assigns each source its first ranked candidate: the ranking just changed.
    AssignNodeMatches(out.similarity, input.verification.assignment,
                      input.verification.min_similarity, &out.matching);
  }
  return out;
}

}  // namespace sgalign

// Node-matching metrics of the paper's tables (method.md section 5): MRR, Hits@1..5 with the
// union candidate set (all other nodes of both graphs) and with the reference-only set, SGAR
// (R@top-2, R@top-50%, R@all) and IGAR. One place defines each metric; `sgalign eval` and the
// tests use these.
//
// NodeMatchingAccumulator is not thread-safe; use one per thread and Merge().
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sgalign/eval/bootstrap.h"
#include "sgalign/matching/node_matching.h"

namespace sgalign {

struct NodeMatchingMetrics {
  int pairs = 0;
  int anchors = 0;
  double mrr = 0.0;              // union candidates (the paper's protocol)
  std::array<double, 5> hits{};  // Hits@1..5, union candidates
  double mrr_ref_only = 0.0;     // candidates = reference nodes only
  std::array<double, 5> hits_ref_only{};
  double sgar_top2 = 0.0;   // SGAR R@top-2
  double sgar_top50 = 0.0;  // SGAR R@top-50% (floor(n/2), at least 1)
  double sgar_all = 0.0;    // SGAR R@all
  double igar = 0.0;        // mean over pairs of self-matched anchors / anchors
  // 95 % intervals by room (bootstrap.h) of mrr and hits[0]; pairs added without a room form
  // one group.
  Interval mrr_ci{};
  Interval hits1_ci{};
};

// Rank (1-based) of the true counterpart among the candidates: 1 + the number of other
// candidates at least as similar. Ties count against the anchor, so that a collapsed encoder
// (one vector for every node) scores as the worst case, not as a perfect one; the shipped
// models have no exact tie on the generated test split.
struct AnchorRanking {
  int rank_union = 0;
  int rank_ref_only = 0;
  bool top1_in_own_graph = false;
  bool top1_correct = false;  // the best union candidate is the true counterpart
  float top1_score = 0.F;
};

// Ranks every anchor (src_row, ref_row) of one pair.
std::vector<AnchorRanking> RankAnchors(const PairSimilarity& sim,
                                       const std::vector<std::array<int, 2>>& anchors);

// SGAR of one pair at level m: 1 when the m anchors whose top-1 predictions are the most
// confident (top1_score, ties in the given order) all have a correct top-1, else 0; m is capped
// at the number of anchors. Reads top1_correct and top1_score only.
double AllCorrectAmongMostConfident(std::vector<AnchorRanking> ranked, std::size_t m);

class NodeMatchingAccumulator {
 public:
  // room: the pair's room, the unit the confidence intervals resample (required: pairs given
  // no room would all fall in one group, and the interval would shrink to the point).
  void AddPair(const PairSimilarity& sim, const std::vector<std::array<int, 2>>& anchors,
               const std::string& room);
  void Merge(const NodeMatchingAccumulator& other);
  NodeMatchingMetrics Finish() const;

 private:
  int pairs_ = 0;
  long anchors_ = 0;
  double rr_sum_ = 0.0, rr_ref_sum_ = 0.0;
  std::array<long, 5> hits_{}, hits_ref_{};
  double sgar_top2_ = 0.0, sgar_top50_ = 0.0, sgar_all_ = 0.0, igar_sum_ = 0.0;
  GroupedSums rr_by_room_, hits1_by_room_;
};

}  // namespace sgalign

// Metrics of verified node matching and of the one-to-one assignment (method.md section 6),
// next to the paper's rankings (node_matching_metrics.h). One place defines each:
//  - Verified ranking: the rank of each anchor's true counterpart in the re-ranked list of the
//    source node's reference nodes (VerifiedMatching::ranking; reference nodes only, so compare
//    with the paper's ref-only MRR / Hits@K). MRR, Hits@1..5 micro-averaged over anchors;
//    verified_pairs = fraction of pairs whose verification succeeded.
//  - Assignment: precision = correct assigned pairs / assigned pairs, recall = correct assigned
//    pairs / anchors, F1 their harmonic mean (each 0 when its denominator is); micro-averaged
//    over pairs. Unmatched accuracy: of the kept nodes of both graphs that have no counterpart
//    (not in any anchor), the fraction the assignment left unmatched.
//
// The accumulators are not thread-safe; use one per thread and Merge().
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sgalign/eval/bootstrap.h"
#include "sgalign/matching/match_verification.h"

namespace sgalign {

struct VerifiedRankingMetrics {
  int pairs = 0;
  int anchors = 0;
  double verified_pairs = 0.0;
  double mrr = 0.0;
  std::array<double, 5> hits{};
  // SGAR (node_matching_metrics.h) on the verified ranking: each anchor's top-1 reference
  // candidate and its similarity; the candidates are the reference's nodes only.
  double sgar_top2 = 0.0;
  double sgar_top50 = 0.0;
  double sgar_all = 0.0;
  Interval mrr_ci{};  // 95 % intervals by room (bootstrap.h)
  Interval hits1_ci{};
  GroupedSums rr_by_room;     // reciprocal ranks by room (Ratio() = mrr), for paired comparisons
  GroupedSums hits1_by_room;  // top-1 hits by room (Ratio() = hits[0])
};

struct AssignmentMetrics {
  int pairs = 0;
  long assigned = 0;
  long correct = 0;
  long anchors = 0;
  double precision = 0.0;
  double recall = 0.0;
  double f1 = 0.0;
  long without_counterpart = 0;  // kept nodes of both graphs in no anchor
  long left_unmatched = 0;       // of those, left unmatched by the assignment
  double unmatched_accuracy = 0.0;
  // F1 by room: 2 correct / (assigned + anchors) per room (Ratio() = f1), for paired comparisons.
  GroupedSums f1_by_room;
  Interval f1_ci{};  // 95 % interval by room (bootstrap.h)
};

class VerifiedRankingAccumulator {
 public:
  // anchors: (source row, reference row) of the true pairs.
  void AddPair(const VerifiedMatching& matching, const std::vector<std::array<int, 2>>& anchors,
               const std::string& room = {});
  void Merge(const VerifiedRankingAccumulator& other);
  VerifiedRankingMetrics Finish() const;

 private:
  int pairs_ = 0, verified_ = 0;
  long anchors_ = 0;
  double rr_sum_ = 0.0;
  std::array<long, 5> hits_{};
  double sgar_top2_ = 0.0, sgar_top50_ = 0.0, sgar_all_ = 0.0;
  GroupedSums rr_by_room_, hits1_by_room_;
};

class AssignmentAccumulator {
 public:
  void AddPair(const VerifiedMatching& matching, const std::vector<std::array<int, 2>>& anchors,
               int n_src, int n_ref, const std::string& room = {});
  void Merge(const AssignmentAccumulator& other);
  AssignmentMetrics Finish() const;

 private:
  AssignmentMetrics sums_;
};

}  // namespace sgalign

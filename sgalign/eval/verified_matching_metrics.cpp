#include "sgalign/eval/verified_matching_metrics.h"

#include <algorithm>
#include <cstddef>
#include <set>
#include <utility>
#include <vector>

#include "sgalign/eval/node_matching_metrics.h"

namespace sgalign {

void VerifiedRankingAccumulator::AddPair(const VerifiedMatching& matching,
                                         const std::vector<std::array<int, 2>>& anchors,
                                         const std::string& room) {
  if (anchors.empty()) return;
  ++pairs_;
  if (matching.verified) ++verified_;
  std::vector<AnchorRanking> top1;
  top1.reserve(anchors.size());
  for (const auto& [src, ref] : anchors) {
    const auto& ranked = matching.ranking[static_cast<std::size_t>(src)];
    AnchorRanking a;
    if (!ranked.empty()) {
      a.top1_correct = ranked.front().ref_row == ref;
      a.top1_score = ranked.front().score;
    }
    top1.push_back(a);
    const auto it = std::find_if(ranked.begin(), ranked.end(),
                                 [&](const RankedCandidate& c) { return c.ref_row == ref; });
    const long rank = it == ranked.end() ? static_cast<long>(ranked.size()) + 1
                                         : static_cast<long>(it - ranked.begin()) + 1;
    ++anchors_;
    rr_sum_ += 1.0 / static_cast<double>(rank);
    rr_by_room_.Add(room, 1.0 / static_cast<double>(rank));
    hits1_by_room_.Add(room, rank <= 1 ? 1.0 : 0.0);
    for (int k = 0; k < 5; ++k) {
      if (rank <= k + 1) ++hits_[static_cast<std::size_t>(k)];
    }
  }
  sgar_top2_ += AllCorrectAmongMostConfident(top1, 2);
  sgar_top50_ += AllCorrectAmongMostConfident(top1, std::max<std::size_t>(1, top1.size() / 2));
  sgar_all_ += AllCorrectAmongMostConfident(std::move(top1), anchors.size());
}

void VerifiedRankingAccumulator::Merge(const VerifiedRankingAccumulator& o) {
  pairs_ += o.pairs_;
  verified_ += o.verified_;
  anchors_ += o.anchors_;
  rr_sum_ += o.rr_sum_;
  for (std::size_t k = 0; k < 5; ++k) hits_[k] += o.hits_[k];
  sgar_top2_ += o.sgar_top2_;
  sgar_top50_ += o.sgar_top50_;
  sgar_all_ += o.sgar_all_;
  rr_by_room_.Merge(o.rr_by_room_);
  hits1_by_room_.Merge(o.hits1_by_room_);
}

VerifiedRankingMetrics VerifiedRankingAccumulator::Finish() const {
  VerifiedRankingMetrics m;
  m.pairs = pairs_;
  m.anchors = static_cast<int>(anchors_);
  if (pairs_ == 0 || anchors_ == 0) return m;
  m.verified_pairs = static_cast<double>(verified_) / pairs_;
  m.mrr = rr_sum_ / static_cast<double>(anchors_);
  for (std::size_t k = 0; k < 5; ++k)
    m.hits[k] = static_cast<double>(hits_[k]) / static_cast<double>(anchors_);
  m.sgar_top2 = sgar_top2_ / pairs_;
  m.sgar_top50 = sgar_top50_ / pairs_;
  m.sgar_all = sgar_all_ / pairs_;
  m.mrr_ci = rr_by_room_.Bootstrap95();
  m.hits1_ci = hits1_by_room_.Bootstrap95();
  m.rr_by_room = rr_by_room_;
  m.hits1_by_room = hits1_by_room_;
  return m;
}

void AssignmentAccumulator::AddPair(const VerifiedMatching& matching,
                                    const std::vector<std::array<int, 2>>& anchors, int n_src,
                                    int n_ref, const std::string& room) {
  if (anchors.empty()) return;
  ++sums_.pairs;
  std::set<std::pair<int, int>> truth;
  std::set<int> src_with;
  std::set<int> ref_with;
  for (const auto& [s, r] : anchors) {
    truth.emplace(s, r);
    src_with.insert(s);
    ref_with.insert(r);
  }
  sums_.anchors += static_cast<long>(truth.size());
  sums_.assigned += static_cast<long>(matching.assignment.size());
  long correct = 0;
  for (const AssignedPair& p : matching.assignment) {
    if (truth.count({p.src_row, p.ref_row})) ++correct;
  }
  sums_.correct += correct;
  sums_.f1_by_room.Add(room, 2.0 * static_cast<double>(correct),
                       static_cast<double>(matching.assignment.size() + truth.size()));
  for (int s = 0; s < n_src; ++s) {
    if (src_with.count(s)) continue;
    ++sums_.without_counterpart;
    if (std::binary_search(matching.unmatched_src_rows.begin(), matching.unmatched_src_rows.end(),
                           s))
      ++sums_.left_unmatched;
  }
  for (int r = 0; r < n_ref; ++r) {
    if (ref_with.count(r)) continue;
    ++sums_.without_counterpart;
    if (std::binary_search(matching.unmatched_ref_rows.begin(), matching.unmatched_ref_rows.end(),
                           r))
      ++sums_.left_unmatched;
  }
}

void AssignmentAccumulator::Merge(const AssignmentAccumulator& o) {
  sums_.pairs += o.sums_.pairs;
  sums_.assigned += o.sums_.assigned;
  sums_.correct += o.sums_.correct;
  sums_.anchors += o.sums_.anchors;
  sums_.without_counterpart += o.sums_.without_counterpart;
  sums_.left_unmatched += o.sums_.left_unmatched;
  sums_.f1_by_room.Merge(o.sums_.f1_by_room);
}

AssignmentMetrics AssignmentAccumulator::Finish() const {
  AssignmentMetrics m = sums_;
  const auto ratio = [](long a, long b) {
    return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0;
  };
  m.precision = ratio(m.correct, m.assigned);
  m.recall = ratio(m.correct, m.anchors);
  m.f1 =
      m.precision + m.recall > 0.0 ? 2.0 * m.precision * m.recall / (m.precision + m.recall) : 0.0;
  m.unmatched_accuracy = ratio(m.left_unmatched, m.without_counterpart);
  m.f1_ci = m.f1_by_room.Bootstrap95();
  return m;
}

}  // namespace sgalign

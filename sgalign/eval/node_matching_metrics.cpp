#include "sgalign/eval/node_matching_metrics.h"

#include <algorithm>

namespace sgalign {

std::vector<AnchorRanking> RankAnchors(const PairSimilarity& sim,
                                       const std::vector<std::array<int, 2>>& anchors) {
  std::vector<AnchorRanking> out;
  out.reserve(anchors.size());
  const Eigen::Index n_src = sim.src_ref.rows();
  const Eigen::Index n_ref = sim.src_ref.cols();
  for (const auto& [s, r] : anchors) {
    AnchorRanking a;
    const float truth = sim.src_ref(s, r);
    int better_ref = 0;
    int best_ref_col = 0;
    for (Eigen::Index j = 0; j < n_ref; ++j) {
      // A candidate as similar as the truth counts against it: a collapsed encoder (every node
      // the same vector) must not score as if it ranked the truth first.
      if (j != r && sim.src_ref(s, j) >= truth) ++better_ref;
      if (sim.src_ref(s, j) > sim.src_ref(s, best_ref_col)) best_ref_col = static_cast<int>(j);
    }
    int better_own = 0;
    float best_own = -2.F;
    for (Eigen::Index j = 0; j < n_src; ++j) {
      if (j == s) continue;
      if (sim.src_src(s, j) >= truth) ++better_own;
      best_own = std::max(best_own, sim.src_src(s, j));
    }
    const float best_ref = sim.src_ref(s, best_ref_col);
    a.rank_ref_only = 1 + better_ref;
    a.rank_union = 1 + better_ref + better_own;
    a.top1_in_own_graph = best_own > best_ref;
    a.top1_correct = !a.top1_in_own_graph && best_ref_col == r;
    a.top1_score = std::max(best_own, best_ref);
    out.push_back(a);
  }
  return out;
}

// SGAR: sort the pair's anchors by the confidence of their top-1 prediction, most confident
// first; the pair counts as aligned at level m if all of the first m predictions are correct.
double AllCorrectAmongMostConfident(std::vector<AnchorRanking> ranked, std::size_t m) {
  std::stable_sort(
      ranked.begin(), ranked.end(),
      [](const AnchorRanking& a, const AnchorRanking& b) { return a.top1_score > b.top1_score; });
  m = std::min(m, ranked.size());
  for (std::size_t i = 0; i < m; ++i) {
    if (!ranked[i].top1_correct) return 0.0;
  }
  return 1.0;
}

void NodeMatchingAccumulator::AddPair(const PairSimilarity& sim,
                                      const std::vector<std::array<int, 2>>& anchors,
                                      const std::string& room) {
  if (anchors.empty()) return;
  const std::vector<AnchorRanking> ranked = RankAnchors(sim, anchors);
  ++pairs_;
  int self = 0;
  for (const AnchorRanking& a : ranked) {
    ++anchors_;
    rr_sum_ += 1.0 / a.rank_union;
    rr_ref_sum_ += 1.0 / a.rank_ref_only;
    rr_by_room_.Add(room, 1.0 / a.rank_union);
    hits1_by_room_.Add(room, a.rank_union <= 1 ? 1.0 : 0.0);
    for (int k = 0; k < 5; ++k) {
      if (a.rank_union <= k + 1) ++hits_[static_cast<std::size_t>(k)];
      if (a.rank_ref_only <= k + 1) ++hits_ref_[static_cast<std::size_t>(k)];
    }
    if (a.top1_in_own_graph) ++self;
  }
  const std::size_t n = ranked.size();
  sgar_top2_ += AllCorrectAmongMostConfident(ranked, 2);
  sgar_top50_ += AllCorrectAmongMostConfident(ranked, std::max<std::size_t>(1, n / 2));
  sgar_all_ += AllCorrectAmongMostConfident(ranked, n);
  igar_sum_ += static_cast<double>(self) / static_cast<double>(n);
}

void NodeMatchingAccumulator::Merge(const NodeMatchingAccumulator& o) {
  pairs_ += o.pairs_;
  anchors_ += o.anchors_;
  rr_sum_ += o.rr_sum_;
  rr_ref_sum_ += o.rr_ref_sum_;
  for (std::size_t k = 0; k < 5; ++k) {
    hits_[k] += o.hits_[k];
    hits_ref_[k] += o.hits_ref_[k];
  }
  sgar_top2_ += o.sgar_top2_;
  sgar_top50_ += o.sgar_top50_;
  sgar_all_ += o.sgar_all_;
  igar_sum_ += o.igar_sum_;
  rr_by_room_.Merge(o.rr_by_room_);
  hits1_by_room_.Merge(o.hits1_by_room_);
}

NodeMatchingMetrics NodeMatchingAccumulator::Finish() const {
  NodeMatchingMetrics m;
  m.pairs = pairs_;
  m.anchors = static_cast<int>(anchors_);
  if (anchors_ == 0 || pairs_ == 0) return m;
  const auto na = static_cast<double>(anchors_);
  const auto np = static_cast<double>(pairs_);
  m.mrr = rr_sum_ / na;
  m.mrr_ref_only = rr_ref_sum_ / na;
  for (std::size_t k = 0; k < 5; ++k) {
    m.hits[k] = static_cast<double>(hits_[k]) / na;
    m.hits_ref_only[k] = static_cast<double>(hits_ref_[k]) / na;
  }
  m.sgar_top2 = sgar_top2_ / np;
  m.sgar_top50 = sgar_top50_ / np;
  m.sgar_all = sgar_all_ / np;
  m.igar = igar_sum_ / np;
  m.mrr_ci = rr_by_room_.Bootstrap95();
  m.hits1_ci = hits1_by_room_.Bootstrap95();
  return m;
}

}  // namespace sgalign

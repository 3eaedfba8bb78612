#include "sgalign/matching/node_matching.h"

#include <algorithm>
#include <numeric>

namespace sgalign {

RowMatrixXf NormalisedRows(const RowMatrixXf& embeddings) {
  RowMatrixXf out = embeddings;
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    const float norm = out.row(i).norm();
    out.row(i) /= std::max(norm, 1e-12F);
  }
  return out;
}

RowMatrixXf CosineSimilarity(const RowMatrixXf& a, const RowMatrixXf& b) {
  return NormalisedRows(a) * NormalisedRows(b).transpose();
}

namespace {
// Rounding can put the cosine of two equal rows a few ulps above 1; clamped, so that a
// similarity floor of 1 means "nothing is similar enough".
RowMatrixXf ClampedCosines(const RowMatrixXf& m) { return m.cwiseMax(-1.F).cwiseMin(1.F); }
}  // namespace

SimilarityRows MakeSimilarityRows(const RowMatrixXf& embeddings) {
  SimilarityRows out;
  out.normalised = NormalisedRows(embeddings);
  out.self = ClampedCosines(out.normalised * out.normalised.transpose());
  return out;
}

PairSimilarity ComputePairSimilarity(const SimilarityRows& src, const SimilarityRows& ref) {
  return {ClampedCosines(src.normalised * ref.normalised.transpose()), src.self};
}

PairSimilarity ComputePairSimilarity(const RowMatrixXf& src_embeddings,
                                     const RowMatrixXf& ref_embeddings) {
  const RowMatrixXf src = NormalisedRows(src_embeddings);
  const RowMatrixXf ref = NormalisedRows(ref_embeddings);
  return {ClampedCosines(src * ref.transpose()), ClampedCosines(src * src.transpose())};
}

std::vector<NodeMatch> TopKMatches(const PairSimilarity& sim,
                                   const std::vector<std::int32_t>& src_ids,
                                   const std::vector<std::int32_t>& ref_ids, int k) {
  const auto n_src = static_cast<int>(sim.src_ref.rows());
  const auto n_ref = static_cast<int>(sim.src_ref.cols());
  const int kk = std::clamp(k, 0, n_ref);
  std::vector<NodeMatch> matches(static_cast<std::size_t>(n_src));
  std::vector<int> order(static_cast<std::size_t>(n_ref));
  for (int i = 0; i < n_src; ++i) {
    NodeMatch& m = matches[static_cast<std::size_t>(i)];
    m.src_id = src_ids[static_cast<std::size_t>(i)];
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + kk, order.end(), [&](int a, int b) {
      const float sa = sim.src_ref(i, a);
      const float sb = sim.src_ref(i, b);
      return sa != sb ? sa > sb : a < b;
    });
    for (int c = 0; c < kk; ++c) {
      const int j = order[static_cast<std::size_t>(c)];
      m.candidates.push_back({ref_ids[static_cast<std::size_t>(j)], sim.src_ref(i, j)});
    }
    float best_ref = -2.F;
    if (n_ref > 0) best_ref = sim.src_ref.row(i).maxCoeff();
    float best_own = -2.F;
    for (int j = 0; j < n_src; ++j) {
      if (j != i) best_own = std::max(best_own, sim.src_src(i, j));
    }
    m.best_is_in_own_graph = best_own > best_ref;
  }
  return matches;
}

float AlignmentScore(const std::vector<NodeMatch>& matches, int num_reference_nodes) {
  if (num_reference_nodes <= 0) return 0.F;
  const auto to_reference = std::count_if(matches.begin(), matches.end(), [](const NodeMatch& m) {
    return !m.best_is_in_own_graph && !m.candidates.empty();
  });
  return static_cast<float>(to_reference) / static_cast<float>(num_reference_nodes);
}

}  // namespace sgalign

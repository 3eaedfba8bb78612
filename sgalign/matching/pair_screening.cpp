#include "sgalign/matching/pair_screening.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <utility>

#include "sgalign/matching/node_matching.h"

namespace sgalign {
namespace {

constexpr float kAlone = -2.F;  // below any cosine: a row with no other row in its scene

// Rows of `a` whose best over b beats their best within a, given the product a b^T (block).
template <typename Block>
int RowsBestInOther(const Block& product, const std::vector<float>& own_best) {
  int count = 0;
  for (Eigen::Index r = 0; r < product.rows(); ++r) {
    if (product.row(r).maxCoeff() > own_best[static_cast<std::size_t>(r)]) ++count;
  }
  return count;
}

template <typename Block>
int ColumnsBestInOther(const Block& product, const std::vector<float>& own_best) {
  int count = 0;
  for (Eigen::Index c = 0; c < product.cols(); ++c) {
    if (product.col(c).maxCoeff() > own_best[static_cast<std::size_t>(c)]) ++count;
  }
  return count;
}

template <typename Block>
float ScoreOfProduct(const Block& product, const ScreeningEmbedding& a,
                     const ScreeningEmbedding& b) {
  const int n = static_cast<int>(product.rows() + product.cols());
  const int count = RowsBestInOther(product, a.own_best) + ColumnsBestInOther(product, b.own_best);
  return static_cast<float>(count) / static_cast<float>(n);
}

}  // namespace

ScreeningEmbedding MakeScreeningEmbedding(const RowMatrixXf& joint) {
  ScreeningEmbedding out;
  out.rows = NormalisedRows(joint);
  const Eigen::Index n = out.rows.rows();
  out.own_best.assign(static_cast<std::size_t>(n), kAlone);
  if (n < 2) return out;
  RowMatrixXf self = out.rows * out.rows.transpose();
  self.diagonal().setConstant(kAlone);
  for (Eigen::Index r = 0; r < n; ++r)
    out.own_best[static_cast<std::size_t>(r)] = self.row(r).maxCoeff();
  return out;
}

Status ValidatePairScreeningConfig(const PairScreeningConfig& c) {
  if (c.top_k < 0) return InvalidArgument("pair screening: top_k must be >= 0 (got {})", c.top_k);
  if (!(c.min_score >= 0.F) || std::isnan(c.min_score))
    return InvalidArgument("pair screening: min_score must be >= 0 (got {})", c.min_score);
  return Status::Ok();
}

float PairAlignmentScore(const ScreeningEmbedding& a, const ScreeningEmbedding& b) {
  const RowMatrixXf product = a.rows * b.rows.transpose();
  return ScoreOfProduct(product, a, b);
}

StatusOr<PairScreening> ScreenPairs(std::span<const ScreeningEmbedding* const> scenes,
                                    const PairScreeningConfig& config) {
  SGALIGN_RETURN_IF_ERROR(ValidatePairScreeningConfig(config));
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = scenes.size();
  Eigen::Index width = -1;
  Eigen::Index total_rows = 0;
  std::vector<Eigen::Index> offset(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const ScreeningEmbedding* s = scenes[i];
    if (s == nullptr || s->rows.rows() == 0)
      return InvalidArgument("pair screening: scene {} has no embedding rows", i);
    if (static_cast<std::size_t>(s->rows.rows()) != s->own_best.size())
      return InvalidArgument("pair screening: scene {} has {} rows but {} own-best values", i,
                             s->rows.rows(), s->own_best.size());
    if (width >= 0 && s->rows.cols() != width)
      return InvalidArgument("pair screening: scene {} has width {}, scene 0 {}", i, s->rows.cols(),
                             width);
    width = s->rows.cols();
    total_rows += s->rows.rows();
    offset[i + 1] = total_rows;
  }
  PairScreening out;
  if (n < 2) return out;
  out.screened_pairs = static_cast<std::int64_t>(n) * static_cast<std::int64_t>(n - 1) / 2;
  // Every scene's rows in one matrix, so that scene i meets all later scenes in one product.
  RowMatrixXf all(total_rows, width);
  for (std::size_t i = 0; i < n; ++i)
    all.middleRows(offset[i], scenes[i]->rows.rows()) = scenes[i]->rows;

  std::vector<float> score(n * n, 0.F);  // symmetric; row i = scene i's scores with the others
  RowMatrixXf product;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Eigen::Index rest = total_rows - offset[i + 1];
    product.noalias() = scenes[i]->rows * all.bottomRows(rest).transpose();
    for (std::size_t j = i + 1; j < n; ++j) {
      const auto block = product.middleCols(offset[j] - offset[i + 1], scenes[j]->rows.rows());
      const float s = ScoreOfProduct(block, *scenes[i], *scenes[j]);
      score[i * n + j] = s;
      score[j * n + i] = s;
    }
  }

  std::set<std::pair<int, int>> chosen;
  std::vector<int> order(n - 1);
  for (std::size_t i = 0; i < n; ++i) {
    order.clear();
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      order.push_back(static_cast<int>(j));
      if (score[i * n + j] >= config.min_score) {
        chosen.emplace(static_cast<int>(std::min(i, j)), static_cast<int>(std::max(i, j)));
      }
    }
    const std::size_t k = std::min(order.size(), static_cast<std::size_t>(config.top_k));
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(),
                      [&](int a, int b) {
                        const float sa = score[i * n + static_cast<std::size_t>(a)];
                        const float sb = score[i * n + static_cast<std::size_t>(b)];
                        return sa > sb || (sa == sb && a < b);
                      });
    for (std::size_t r = 0; r < k; ++r) {
      const int j = order[r];
      chosen.emplace(std::min(static_cast<int>(i), j), std::max(static_cast<int>(i), j));
    }
  }
  out.candidates.reserve(chosen.size());
  for (const auto& [a, b] : chosen) {
    out.candidates.push_back(
        {a, b, score[static_cast<std::size_t>(a) * n + static_cast<std::size_t>(b)]});
  }
  out.score_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace sgalign

#include "sgalign/model/layers.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sgalign::model {
namespace {

template <typename T>
void GrowTo(std::vector<T>* buffer, std::size_t size) {
  if (buffer->size() < size) buffer->resize(size);
}

// y = x w^T, through `gemm` when given and every operand is contiguous.
void MultiplyByTransposed(const ConstMatrixRef& x, const RowMatrixXf& w, MatrixRef y,
                          GemmAbtFunction gemm) {
  const bool contiguous = (x.rows() <= 1 || x.outerStride() == x.cols()) &&
                          (y.rows() <= 1 || y.outerStride() == y.cols());
  if (gemm != nullptr && contiguous && x.rows() > 0) {
    gemm(x.data(), w.data(), y.data(), static_cast<int>(x.rows()), static_cast<int>(x.cols()),
         static_cast<int>(w.rows()));
  } else {
    y.noalias() = x * w.transpose();
  }
}

}  // namespace

void ApplyLinear(const LinearWeights& layer, const ConstMatrixRef& x, MatrixRef y,
                 GemmAbtFunction gemm) {
  MultiplyByTransposed(x, layer.weight, y, gemm);
  y.rowwise() += layer.bias;
}

void ApplyElu(MatrixRef x) {
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      float& v = x(r, c);
      if (v <= 0.0F) v = std::expm1(v);
    }
  }
}

void NormaliseRows(MatrixRef x) {
  constexpr float kEps = 1e-12F;  // torch.nn.functional.normalize's default
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    const float norm = x.row(r).norm();
    x.row(r) /= std::max(norm, kEps);
  }
}

Status BuildIncomingEdges(int num_nodes, std::span<const std::array<std::int32_t, 2>> edges,
                          IncomingEdges* graph) {
  if (num_nodes < 0) return InvalidArgument("negative node count {}", num_nodes);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto [source, target] = edges[e];
    if (source < 0 || source >= num_nodes || target < 0 || target >= num_nodes) {
      return InvalidArgument("edge {} ({} -> {}) refers to a node outside [0, {})", e, source,
                             target, num_nodes);
    }
  }
  // Counting sort by target; self-loops from the input are skipped, one per node appended last.
  std::vector<std::int32_t>& offsets = graph->offsets;
  offsets.assign(static_cast<std::size_t>(num_nodes) + 1, 0);
  for (const auto& [source, target] : edges) {
    if (source != target) ++offsets[static_cast<std::size_t>(target) + 1];
  }
  for (int i = 0; i < num_nodes; ++i) {
    offsets[static_cast<std::size_t>(i) + 1] += offsets[static_cast<std::size_t>(i)] + 1;
  }
  graph->sources.resize(offsets.back());
  std::vector<std::int32_t>& fill = graph->cursor;
  fill.assign(offsets.begin(), offsets.end() - 1);
  for (const auto& [source, target] : edges) {
    if (source != target) graph->sources[fill[static_cast<std::size_t>(target)]++] = source;
  }
  for (int i = 0; i < num_nodes; ++i) graph->sources[fill[static_cast<std::size_t>(i)]] = i;
  return Status::Ok();
}

void ApplyGat(const GatWeights& layer, const IncomingEdges& graph, const ConstMatrixRef& x,
              GatScratch* scratch, MatrixRef out, GemmAbtFunction gemm) {
  const Eigen::Index n = x.rows();
  const std::size_t num_edges = graph.sources.size();
  GrowTo(&scratch->projected, static_cast<std::size_t>(n) * kGatDims);
  GrowTo(&scratch->alpha_src, static_cast<std::size_t>(n) * kGatHeads);
  GrowTo(&scratch->alpha_dst, static_cast<std::size_t>(n) * kGatHeads);
  GrowTo(&scratch->coefficients, num_edges * kGatHeads);

  Eigen::Map<RowMatrixXf> projected(scratch->projected.data(), n, kGatDims);
  MultiplyByTransposed(x, layer.lin, projected, gemm);
  Eigen::Map<RowMatrixXf> alpha_src(scratch->alpha_src.data(), n, kGatHeads);
  Eigen::Map<RowMatrixXf> alpha_dst(scratch->alpha_dst.data(), n, kGatHeads);
  for (int h = 0; h < kGatHeads; ++h) {
    const auto head = projected.middleCols(h * kGatHeadDims, kGatHeadDims);
    alpha_src.col(h).noalias() = head * layer.att_src.row(h).transpose();
    alpha_dst.col(h).noalias() = head * layer.att_dst.row(h).transpose();
  }

  out.setZero();
  float* coefficients = scratch->coefficients.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::int32_t begin = graph.offsets[static_cast<std::size_t>(i)];
    const std::int32_t end = graph.offsets[static_cast<std::size_t>(i) + 1];
    for (int h = 0; h < kGatHeads; ++h) {
      // Numerically stable softmax over i's incoming edges.
      float max_logit = -std::numeric_limits<float>::infinity();
      for (std::int32_t e = begin; e < end; ++e) {
        const float logit = alpha_src(graph.sources[static_cast<std::size_t>(e)], h) +
                            alpha_dst(i, h);
        const float activated = logit > 0.0F ? logit : kGatNegativeSlope * logit;
        coefficients[static_cast<std::size_t>(e) * kGatHeads + h] = activated;
        max_logit = std::max(max_logit, activated);
      }
      float sum = 0.0F;
      for (std::int32_t e = begin; e < end; ++e) {
        float& c = coefficients[static_cast<std::size_t>(e) * kGatHeads + h];
        c = std::exp(c - max_logit);
        sum += c;
      }
      auto out_head = out.row(i).segment(h * kGatHeadDims, kGatHeadDims);
      for (std::int32_t e = begin; e < end; ++e) {
        const std::int32_t j = graph.sources[static_cast<std::size_t>(e)];
        const float a = coefficients[static_cast<std::size_t>(e) * kGatHeads + h] / sum;
        out_head += a * projected.row(j).segment(h * kGatHeadDims, kGatHeadDims);
      }
    }
  }
  out.rowwise() += layer.bias;
}

void PointMlpMaxPoolReference(const LinearWeights (&mlp)[3], const ConstMatrixRef& points,
                              int num_points, const Eigen::Vector3f& origin, MatrixRef pooled) {
  const Eigen::Index n = pooled.rows();
  for (Eigen::Index o = 0; o < n; ++o) {
    RowMatrixXf h = points.middleRows(o * num_points, num_points);
    h.rowwise() -= origin.transpose();
    for (const LinearWeights& layer : mlp) {
      RowMatrixXf next = h * layer.weight.transpose();
      next.rowwise() += layer.bias;
      h = next.cwiseMax(0.0F);
    }
    pooled.row(o) = h.colwise().maxCoeff();
  }
}

std::array<float, kNumModalities> ModalityWeights(const Eigen::Vector4f& logits,
                                                  Modalities enabled) {
  std::array<float, kNumModalities> weights{};
  float max_logit = -std::numeric_limits<float>::infinity();
  for (const Modality m : kModalityOrder) {
    if (enabled.Has(m)) max_logit = std::max(max_logit, logits[static_cast<int>(m)]);
  }
  float sum = 0.0F;
  for (const Modality m : kModalityOrder) {
    if (!enabled.Has(m)) continue;
    const int k = static_cast<int>(m);
    weights[k] = std::exp(logits[k] - max_logit);
    sum += weights[k];
  }
  for (float& w : weights) w = sum > 0.0F ? w / sum : 0.0F;
  return weights;
}

void ConcatenateJoint(const std::array<const RowMatrixXf*, kNumModalities>& embeddings,
                      const std::array<float, kNumModalities>& weights, Modalities enabled,
                      MatrixRef joint) {
  for (const Modality m : kModalityOrder) {
    if (!enabled.Has(m)) continue;
    const int k = static_cast<int>(m);
    joint.middleCols(enabled.BlockIndex(m) * kEmbeddingDims, kEmbeddingDims) =
        weights[k] * (*embeddings[k]);
  }
}

}  // namespace sgalign::model

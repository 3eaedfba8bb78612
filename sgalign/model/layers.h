// The layers of the SGAligner model (method.md section 3) as small functions over row-major
// Eigen matrices, one row per object. They write into caller-owned outputs of the right size
// (Eigen::Ref: a matrix or a Map over a workspace buffer) and never allocate unless a scratch
// buffer has to grow. Sizes are the caller's contract (checked by SgalignerModel::Embed before
// any layer runs); in debug builds Eigen asserts them.
//
// Thread-safety: pure functions; distinct outputs may be computed from any thread.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/status.h"
#include "sgalign/model/model_weights.h"
#include "sgalign/model/modalities.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign::model {

using ConstMatrixRef = Eigen::Ref<const RowMatrixXf>;
using MatrixRef = Eigen::Ref<RowMatrixXf>;

// c [m, n] = a [m, k] * b^T with b [n, k], all row-major and contiguous: the product of every
// Linear layer. The model passes its kernel variant's (encoder_kernels.h: SIMD, and packing
// buffers on the stack, so no heap allocation); nullptr computes it with Eigen here.
using GemmAbtFunction = void (*)(const float* a, const float* b, float* c, int m, int k, int n);

// y = x W^T + b (PyTorch's nn.Linear), y [rows, out].
void ApplyLinear(const LinearWeights& layer, const ConstMatrixRef& x, MatrixRef y,
                 GemmAbtFunction gemm = nullptr);

// In place: x = x > 0 ? x : exp(x) - 1 (ELU, alpha 1).
void ApplyElu(MatrixRef x);

// In place: every row divided by max(||row||_2, 1e-12) (torch.nn.functional.normalize).
void NormaliseRows(MatrixRef x);

// The incoming edges of every node for message passing, self-loops included: node i receives
// from sources[offsets[i]] .. sources[offsets[i+1]-1]; the last one is i itself.
struct IncomingEdges {
  std::vector<std::int32_t> offsets;  // num_nodes + 1
  std::vector<std::int32_t> sources;
  std::vector<std::int32_t> cursor;   // scratch of BuildIncomingEdges
  int num_nodes() const { return offsets.empty() ? 0 : static_cast<int>(offsets.size()) - 1; }
};

// From directed (source, target) edges, as GATConv prepares them: self-loops in the input are
// dropped, then one self-loop per node is added; duplicate edges are kept (each one takes part
// in the softmax, as in PyTorch Geometric). INVALID_ARGUMENT naming the edge when an index is
// outside [0, num_nodes). Reuses the capacity of *graph.
Status BuildIncomingEdges(int num_nodes, std::span<const std::array<std::int32_t, 2>> edges,
                          IncomingEdges* graph);

// Scratch of ApplyGat, grown on demand and reused between calls.
struct GatScratch {
  std::vector<float> projected;     // num_nodes x 256: lin(x)
  std::vector<float> alpha_src;     // num_nodes x heads
  std::vector<float> alpha_dst;     // num_nodes x heads
  std::vector<float> coefficients;  // incoming edges x heads
};

// One GATConv layer (PyTorch Geometric semantics, method.md section 3): x' = x lin^T viewed as
// [n, heads, 128]; for edge j -> i and head h, e = LeakyReLU_0.2(<x'_j, att_src_h> +
// <x'_i, att_dst_h>), a = softmax of e over i's incoming edges; out_i = concat_h sum_j a x'_j,
// plus bias. out [n, 256].
void ApplyGat(const GatWeights& layer, const IncomingEdges& graph, const ConstMatrixRef& x,
              GatScratch* scratch, MatrixRef out, GemmAbtFunction gemm = nullptr);

// Reference implementation of the object encoder's per-point MLP and max-pool (the SIMD
// kernels in encoder_kernels.h must match it): pooled [n, 256], row o = max over object o's
// points of ReLU(W2 ReLU(W1 ReLU(W0 (p - origin) + b0) + b1) + b2). points [n * P, 3].
void PointMlpMaxPoolReference(const LinearWeights (&mlp)[3], const ConstMatrixRef& points,
                              int num_points, const Eigen::Vector3f& origin, MatrixRef pooled);

// Softmax of the enabled modalities' logits (P,S,R,A order); disabled modalities get 0.
std::array<float, kNumModalities> ModalityWeights(const Eigen::Vector4f& logits,
                                                  Modalities enabled);

// joint [n, 100 * enabled.count()]: block b = weight of the b-th enabled modality (P,S,R,A
// order) times its normalised embedding. embeddings are indexed by Modality; disabled ones are
// not read.
void ConcatenateJoint(const std::array<const RowMatrixXf*, kNumModalities>& embeddings,
                      const std::array<float, kNumModalities>& weights, Modalities enabled,
                      MatrixRef joint);

}  // namespace sgalign::model

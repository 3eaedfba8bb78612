// The object encoder in BF16 (-mavx512f -mavx512vl -mavx512bw -mavx512dq -mavx512bf16 -mavx2
// -mfma; sgalign/model/CMakeLists.txt), for CPUs with AVX512-BF16. Same contract as the FP32
// PoolObjectFeatures (encoder_kernels.h), in this arithmetic:
//   layer 0 (3 -> 64)    FP32 FMAs as in the FP32 kernels; its ReLU output rounded to bf16;
//   layer 1 (64 -> 128)  bf16 x bf16 products summed in FP32 (_mm512_dpbf16_ps), bias and ReLU
//                        in FP32, the result rounded to bf16 as layer 2's input;
//   layer 2 (128 -> 256) the same products, the max over the block's points taken right on the
//                        FP32 accumulators; bias and ReLU once per object after the pooling
//                        (max_p ReLU(y_p + b) = ReLU(max_p y_p + b)), as the FP32 kernels do.
// The weights of layers 1 and 2 come packed by PackBf16Weights (encoder_kernels.h).
//
// Register blocking: a block of kRowBlock = 6 points by one panel of 4 x 16 output columns keeps
// 24 FP32 accumulators in zmm registers; each input pair p then costs 4 weight loads and 6
// broadcasts of a point's (a[r, 2p], a[r, 2p + 1]) for 24 dot-product instructions of 32
// multiply-adds each. Layer 2 runs panel by panel over all the block's points, so that a panel's
// 16 KiB of weights stays in the L1 cache while the activations stream from L2.
//
// Nothing here includes Eigen or instantiates a library template (encoder_kernels.h: no inline
// code may be shared with the other variants); Eigen's name is still made private in case a
// header ever brings it in. Everything but PoolObjectFeatures has internal linkage.
#define Eigen sgalign_eigen_avx512bf16

#include <immintrin.h>

#include <cstddef>
#include <cstdint>
#include <limits>

#include "sgalign/model/encoder_kernels.h"

namespace sgalign::model::kernels::avx512bf16 {
namespace {

constexpr int kRowBlock = 6;                     // points of the register block
constexpr int kGroups = kBf16PanelColumns / 16;  // zmm columns of the register block
constexpr int kL0Pairs = kHidden0 / 2;           // bf16 pairs in a row of layer 1's input
constexpr int kL1Pairs = kHidden1 / 2;           // ... of layer 2's input
constexpr int kL1Panels = kHidden1 / kBf16PanelColumns;
constexpr int kL2Panels = kHidden2 / kBf16PanelColumns;
constexpr int kVectorBf16 = 32;  // bf16 elements in one zmm register
static_assert(kGroups == 4 && kHidden1 % kBf16PanelColumns == 0 &&
              kHidden2 % kBf16PanelColumns == 0 && kHidden0 % 32 == 0);
// The block's bf16 activations (a0: kL0Pairs, a1: kL1Pairs 32-bit pairs per point) fit in the
// scratch sized for the FP32 kernels.
static_assert(kL0Pairs + kL1Pairs <= kHidden0 + kHidden1 + kHidden2);

// The scratch is float storage; the bf16 pairs are moved in and out of it as raw 32-bit lanes
// (float loads and si512 stores never alter bits), so no pointer of another type aliases it.
inline __m512bh BroadcastPair(const float* pair) {
  return reinterpret_cast<__m512bh>(_mm512_castps_si512(_mm512_set1_ps(*pair)));
}

inline __m512bh LoadWeights(const std::uint16_t* w) {
  return reinterpret_cast<__m512bh>(_mm512_loadu_si512(w));
}

// 32 bf16 = (lo[0..15], hi[0..15]) rounded to nearest even, stored as 16 pairs.
inline void StoreBf16(float* out, __m512 lo, __m512 hi) {
  _mm512_storeu_si512(out, reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo)));
}

// a0 (rows x kL0Pairs pairs) = bf16(ReLU((x - origin) W0^T + b0)): the K = 3 layer in FP32, the
// same FMA order as the FP32 kernels (b0 + wx px + wy py + wz pz).
void FirstLayer(const float* __restrict x, int rows, const float* __restrict origin,
                const float* __restrict w0_t, const float* __restrict b0, float* __restrict a0) {
  __m512 wx[kGroups];
  __m512 wy[kGroups];
  __m512 wz[kGroups];
  __m512 bias[kGroups];
#pragma GCC unroll 4
  for (int g = 0; g < kGroups; ++g) {
    wx[g] = _mm512_loadu_ps(w0_t + 16 * g);
    wy[g] = _mm512_loadu_ps(w0_t + kHidden0 + 16 * g);
    wz[g] = _mm512_loadu_ps(w0_t + 2 * kHidden0 + 16 * g);
    bias[g] = _mm512_loadu_ps(b0 + 16 * g);
  }
  const __m512 zero = _mm512_setzero_ps();
  for (int r = 0; r < rows; ++r) {
    const __m512 px = _mm512_set1_ps(x[3 * r] - origin[0]);
    const __m512 py = _mm512_set1_ps(x[3 * r + 1] - origin[1]);
    const __m512 pz = _mm512_set1_ps(x[3 * r + 2] - origin[2]);
    __m512 v[kGroups];
#pragma GCC unroll 4
    for (int g = 0; g < kGroups; ++g) {
      v[g] = _mm512_fmadd_ps(wx[g], px, bias[g]);
      v[g] = _mm512_fmadd_ps(wy[g], py, v[g]);
      v[g] = _mm512_fmadd_ps(wz[g], pz, v[g]);
      v[g] = _mm512_max_ps(v[g], zero);
    }
    float* out = a0 + static_cast<std::ptrdiff_t>(r) * kL0Pairs;
    StoreBf16(out, v[0], v[1]);
    StoreBf16(out + 16, v[2], v[3]);
  }
}

// acc[r][g] = sum over the pairs p of a[r, 2p..2p+1] . w_panel[p, g]: R points of `a` (rows of
// `pairs` pairs) times one packed panel, in FP32.
template <int R>
inline void PanelProducts(const float* __restrict a, int pairs, const std::uint16_t* __restrict w,
                          __m512 (&acc)[R][kGroups]) {
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int g = 0; g < kGroups; ++g) acc[r][g] = _mm512_setzero_ps();
  }
  for (int p = 0; p < pairs; ++p) {
    const std::uint16_t* wp = w + static_cast<std::ptrdiff_t>(p) * kGroups * kVectorBf16;
    const __m512bh w0 = LoadWeights(wp);
    const __m512bh w1 = LoadWeights(wp + kVectorBf16);
    const __m512bh w2 = LoadWeights(wp + 2 * kVectorBf16);
    const __m512bh w3 = LoadWeights(wp + 3 * kVectorBf16);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const __m512bh x = BroadcastPair(a + static_cast<std::ptrdiff_t>(r) * pairs + p);
      acc[r][0] = _mm512_dpbf16_ps(acc[r][0], x, w0);
      acc[r][1] = _mm512_dpbf16_ps(acc[r][1], x, w1);
      acc[r][2] = _mm512_dpbf16_ps(acc[r][2], x, w2);
      acc[r][3] = _mm512_dpbf16_ps(acc[r][3], x, w3);
    }
  }
}

// a1 rows (kL1Pairs pairs each) = bf16(ReLU(a0 W1^T + b1)) for R points.
template <int R>
void HiddenLayerRows(const float* __restrict a0, const std::uint16_t* __restrict w1,
                     const float* __restrict b1, float* __restrict a1) {
  const __m512 zero = _mm512_setzero_ps();
  for (int panel = 0; panel < kL1Panels; ++panel) {
    __m512 acc[R][kGroups];
    PanelProducts<R>(a0, kL0Pairs,
                     w1 + static_cast<std::ptrdiff_t>(panel) * kL0Pairs * kGroups * kVectorBf16,
                     acc);
    __m512 bias[kGroups];
#pragma GCC unroll 4
    for (int g = 0; g < kGroups; ++g) {
      bias[g] = _mm512_loadu_ps(b1 + panel * kBf16PanelColumns + 16 * g);
    }
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      __m512 v[kGroups];
#pragma GCC unroll 4
      for (int g = 0; g < kGroups; ++g) {
        v[g] = _mm512_max_ps(_mm512_add_ps(acc[r][g], bias[g]), zero);
      }
      float* out = a1 + static_cast<std::ptrdiff_t>(r) * kL1Pairs + panel * kBf16PanelColumns / 2;
      StoreBf16(out, v[0], v[1]);
      StoreBf16(out + 16, v[2], v[3]);
    }
  }
}

// running_max[c] = max(running_max[c], max over R points of (a1 W2^T)[r, c]) for the 64 columns
// c of one panel: the max-pool fused on the accumulators, before any bias.
template <int R>
void LastLayerMaxRows(const float* __restrict a1, const std::uint16_t* __restrict w2_panel,
                      float* __restrict running_max) {
  __m512 acc[R][kGroups];
  PanelProducts<R>(a1, kL1Pairs, w2_panel, acc);
#pragma GCC unroll 4
  for (int g = 0; g < kGroups; ++g) {
    __m512 m = _mm512_loadu_ps(running_max + 16 * g);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) m = _mm512_max_ps(m, acc[r][g]);
    _mm512_storeu_ps(running_max + 16 * g, m);
  }
}

// Layer 1 over `rows` points: register blocks of kRowBlock points, the rest in one smaller block.
void HiddenLayer(const float* a0, int rows, const std::uint16_t* w1, const float* b1, float* a1) {
  int r = 0;
  for (; r + kRowBlock <= rows; r += kRowBlock) {
    HiddenLayerRows<kRowBlock>(a0 + static_cast<std::ptrdiff_t>(r) * kL0Pairs, w1, b1,
                               a1 + static_cast<std::ptrdiff_t>(r) * kL1Pairs);
  }
  const float* a0_rest = a0 + static_cast<std::ptrdiff_t>(r) * kL0Pairs;
  float* a1_rest = a1 + static_cast<std::ptrdiff_t>(r) * kL1Pairs;
  static_assert(kRowBlock == 6, "the remainder cases below are 1 .. kRowBlock - 1");
  switch (rows - r) {
    case 5:
      HiddenLayerRows<5>(a0_rest, w1, b1, a1_rest);
      break;
    case 4:
      HiddenLayerRows<4>(a0_rest, w1, b1, a1_rest);
      break;
    case 3:
      HiddenLayerRows<3>(a0_rest, w1, b1, a1_rest);
      break;
    case 2:
      HiddenLayerRows<2>(a0_rest, w1, b1, a1_rest);
      break;
    case 1:
      HiddenLayerRows<1>(a0_rest, w1, b1, a1_rest);
      break;
    default:
      break;
  }
}

// Layer 2 and the max-pool over `rows` points, panel by panel (the panel's weights stay in L1).
void LastLayerMax(const float* a1, int rows, const std::uint16_t* w2, float* running_max) {
  for (int panel = 0; panel < kL2Panels; ++panel) {
    const std::uint16_t* w =
        w2 + static_cast<std::ptrdiff_t>(panel) * kL1Pairs * kGroups * kVectorBf16;
    float* panel_max = running_max + panel * kBf16PanelColumns;
    int r = 0;
    for (; r + kRowBlock <= rows; r += kRowBlock) {
      LastLayerMaxRows<kRowBlock>(a1 + static_cast<std::ptrdiff_t>(r) * kL1Pairs, w, panel_max);
    }
    const float* rest = a1 + static_cast<std::ptrdiff_t>(r) * kL1Pairs;
    switch (rows - r) {
      case 5:
        LastLayerMaxRows<5>(rest, w, panel_max);
        break;
      case 4:
        LastLayerMaxRows<4>(rest, w, panel_max);
        break;
      case 3:
        LastLayerMaxRows<3>(rest, w, panel_max);
        break;
      case 2:
        LastLayerMaxRows<2>(rest, w, panel_max);
        break;
      case 1:
        LastLayerMaxRows<1>(rest, w, panel_max);
        break;
      default:
        break;
    }
  }
}

}  // namespace

void PoolObjectFeatures(const PointMlpView& mlp, const float* points, int num_objects,
                        int num_points, const float* origin, float* pooled, float* scratch) {
  const int block = num_points < kPointBlockRows ? num_points : kPointBlockRows;
  float* a0 = scratch;                                             // block x kL0Pairs pairs
  float* a1 = a0 + static_cast<std::ptrdiff_t>(block) * kL0Pairs;  // block x kL1Pairs pairs
  const __m512 minus_infinity = _mm512_set1_ps(-std::numeric_limits<float>::infinity());
  const __m512 zero = _mm512_setzero_ps();
  for (int o = 0; o < num_objects; ++o) {
    float* pool = pooled + static_cast<std::ptrdiff_t>(o) * kHidden2;
    for (int c = 0; c < kHidden2; c += 16) _mm512_storeu_ps(pool + c, minus_infinity);
    const float* object_points = points + static_cast<std::ptrdiff_t>(o) * num_points * kPointDims;
    for (int start = 0; start < num_points; start += block) {
      const int rows = num_points - start < block ? num_points - start : block;
      FirstLayer(object_points + static_cast<std::ptrdiff_t>(start) * kPointDims, rows, origin,
                 mlp.w0_t, mlp.b0, a0);
      HiddenLayer(a0, rows, mlp.w1_bf16, mlp.b1, a1);
      LastLayerMax(a1, rows, mlp.w2_bf16, pool);
    }
    for (int c = 0; c < kHidden2; c += 16) {
      const __m512 v = _mm512_add_ps(_mm512_loadu_ps(pool + c), _mm512_loadu_ps(mlp.b2 + c));
      _mm512_storeu_ps(pool + c, _mm512_max_ps(v, zero));
    }
  }
}

}  // namespace sgalign::model::kernels::avx512bf16

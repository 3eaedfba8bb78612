// The BF16 object encoder (encoder_kernels_avx512bf16.cpp, ModelOptions::precision = kBf16)
// against the FP32 kernels and against a scalar emulation of its own arithmetic, and the model's
// choice of it. The kernel tests skip on a CPU without AVX512-BF16.
//
// Tolerances. bf16 keeps 8 significant bits, so rounding to nearest changes a value by at most
// u = 2^-8 of itself, and by about 2^-9.5 (RMS) for values spread over a binade. On the way to a
// pooled feature the encoder rounds four operands: the first layer's output and the second
// layer's weights, the second layer's output and the third layer's weights. Each product then
// carries a relative error of up to 2u = 2^-7, typically ~2^-9; over dot products of 64 and 128
// terms the errors partly cancel, and the FP32 accumulation adds only ~2^-24 per addition.
// Measured on the random-init model and the scenes below: per-object cosine of the pooled
// features >= 1 - 6e-6, normwise error (max |bf16 - fp32| over an object's 256 features over
// the object's largest |fp32| feature) <= 5.1e-3, i.e. about 1.3 u. Asserted, with margin for
// other seeds and scenes: cosine >= 0.9995 and normwise error <= 2^-5 = 8 u. Against the scalar
// emulation, which rounds the same operands the same way and sums in double, the measured
// normwise difference is 1.4e-7 (FP32 summation order); 2^-12 is asserted, which allows an
// activation rounded to its other bf16 neighbour now and then yet fails any layout or blocking
// error (those are of the order of the features themselves).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/model/encoder_kernels.h"
#include "sgalign/model/random_init.h"
#include "sgalign/model/sgaligner_model.h"
#include "tests/model/model_test_util.h"

namespace sgalign::model {
namespace {

using kernels::InstructionSet;
using kernels::Precision;

constexpr float kMinPooledCosine = 0.9995F;
constexpr float kMaxNormwiseError = 1.0F / 32.0F;
constexpr float kMaxEmulationError = 1.0F / 4096.0F;
constexpr float kMinEmbeddingCosine = 0.999F;

#define SKIP_WITHOUT_BF16()                                                     \
  if (!kernels::CpuSupports(Precision::kBf16)) {                                \
    GTEST_SKIP() << "this CPU has no AVX512-BF16: the bf16 encoder cannot run"; \
  }

// The per-point MLP of a random-init model with its packed bf16 weights, 64-byte aligned as the
// model holds them.
struct Bf16PointNet {
  ModelWeights weights;
  RowMatrixXf first_t;
  std::vector<std::uint16_t> packed;
  std::uint16_t* w1 = nullptr;
  std::uint16_t* w2 = nullptr;

  explicit Bf16PointNet(std::uint64_t seed) {
    RandomInitOptions options;
    options.seed = seed;
    weights = RandomInitWeights(options);
    first_t = weights.point_mlp[0].weight.transpose();
    const std::size_t n1 = kernels::Bf16PackedElements(kernels::kHidden1, kernels::kHidden0);
    const std::size_t n2 = kernels::Bf16PackedElements(kernels::kHidden2, kernels::kHidden1);
    packed.resize(n1 + n2 + 32);
    const auto address = reinterpret_cast<std::uintptr_t>(packed.data());
    w1 = packed.data() + (64 - address % 64) % 64 / 2;
    w2 = w1 + n1;  // n1 * 2 bytes is a multiple of 64
    kernels::PackBf16Weights(weights.point_mlp[1].weight.data(), kernels::kHidden1,
                             kernels::kHidden0, w1);
    kernels::PackBf16Weights(weights.point_mlp[2].weight.data(), kernels::kHidden2,
                             kernels::kHidden1, w2);
  }

  kernels::PointMlpView View() const {
    const auto& m = weights.point_mlp;
    return {first_t.data(),
            m[0].bias.data(),
            m[1].weight.data(),
            m[1].bias.data(),
            m[2].weight.data(),
            m[2].bias.data(),
            w1,
            w2};
  }
};

RowMatrixXf Pool(const kernels::EncoderKernels& k, const Bf16PointNet& net,
                 const SceneFeatures& scene) {
  RowMatrixXf pooled(scene.num_objects(), kernels::kHidden2);
  // 64-byte aligned scratch, as the model passes it.
  std::vector<float> buffer(kernels::PointMlpScratchFloats(scene.num_points) + 16);
  const auto address = reinterpret_cast<std::uintptr_t>(buffer.data());
  float* scratch = buffer.data() + (64 - address % 64) % 64 / 4;
  const float origin[3] = {scene.centre.x(), scene.centre.y(), scene.centre.z()};
  k.pool_object_features(net.View(), scene.points.data(), scene.num_objects(), scene.num_points,
                         origin, pooled.data(), scratch);
  return pooled;
}

float RoundToBf16(float f) { return kernels::Bf16ToFloat(kernels::FloatToBf16(f)); }

// The BF16 encoder's arithmetic written out in scalar code: the same operands rounded to bf16,
// products summed in double.
RowMatrixXf EmulatedBf16Pool(const ModelWeights& w, const SceneFeatures& scene) {
  const auto& m = w.point_mlp;
  const int n = scene.num_objects();
  const int num_points = scene.num_points;
  RowMatrixXf pooled(n, kernels::kHidden2);
  std::vector<float> h0(kernels::kHidden0);
  std::vector<float> h1(kernels::kHidden1);
  for (int o = 0; o < n; ++o) {
    pooled.row(o).setConstant(-INFINITY);
    for (int p = 0; p < num_points; ++p) {
      const Eigen::Vector3f x =
          scene.points.row(static_cast<Eigen::Index>(o) * num_points + p).transpose() -
          scene.centre;
      for (int c = 0; c < kernels::kHidden0; ++c) {
        const float v = m[0].bias(c) + m[0].weight(c, 0) * x.x() + m[0].weight(c, 1) * x.y() +
                        m[0].weight(c, 2) * x.z();
        h0[c] = RoundToBf16(v > 0.0F ? v : 0.0F);
      }
      for (int c = 0; c < kernels::kHidden1; ++c) {
        double sum = 0.0;
        for (int k = 0; k < kernels::kHidden0; ++k) {
          sum += static_cast<double>(RoundToBf16(m[1].weight(c, k))) * h0[k];
        }
        const float v = static_cast<float>(sum) + m[1].bias(c);
        h1[c] = RoundToBf16(v > 0.0F ? v : 0.0F);
      }
      for (int c = 0; c < kernels::kHidden2; ++c) {
        double sum = 0.0;
        for (int k = 0; k < kernels::kHidden1; ++k) {
          sum += static_cast<double>(RoundToBf16(m[2].weight(c, k))) * h1[k];
        }
        pooled(o, c) = std::max(pooled(o, c), static_cast<float>(sum));
      }
    }
    for (int c = 0; c < kernels::kHidden2; ++c) {
      pooled(o, c) = std::max(0.0F, pooled(o, c) + m[2].bias(c));
    }
  }
  return pooled;
}

struct Agreement {
  float min_cosine = 1.0F;
  float max_normwise_error = 0.0F;
};

// Per row: cosine of a and b, and max |a - b| / max |b|.
Agreement Compare(const RowMatrixXf& a, const RowMatrixXf& b) {
  Agreement result;
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    const float cosine = a.row(r).dot(b.row(r)) / (a.row(r).norm() * b.row(r).norm());
    const float error =
        (a.row(r) - b.row(r)).cwiseAbs().maxCoeff() / b.row(r).cwiseAbs().maxCoeff();
    result.min_cosine = std::min(result.min_cosine, cosine);
    result.max_normwise_error = std::max(result.max_normwise_error, error);
  }
  return result;
}

TEST(Bf16ConversionTest, RoundsToNearestTiesToEven) {
  const auto bits = [](std::uint32_t u) { return std::bit_cast<float>(u); };
  EXPECT_EQ(kernels::FloatToBf16(1.0F), 0x3f80);
  EXPECT_EQ(kernels::FloatToBf16(-2.0F), 0xc000);
  EXPECT_EQ(kernels::FloatToBf16(bits(0x3f808000U)), 0x3f80);  // tie, down to even
  EXPECT_EQ(kernels::FloatToBf16(bits(0x3f818000U)), 0x3f82);  // tie, up to even
  EXPECT_EQ(kernels::FloatToBf16(bits(0x3f808001U)), 0x3f81);  // above the tie
  EXPECT_EQ(kernels::FloatToBf16(bits(0x3f807fffU)), 0x3f80);  // below the tie
  EXPECT_EQ(kernels::FloatToBf16(INFINITY), 0x7f80);
  EXPECT_EQ(kernels::FloatToBf16(bits(0x7f7fffffU)), 0x7f80);  // the largest float rounds up
  EXPECT_TRUE(std::isnan(kernels::Bf16ToFloat(kernels::FloatToBf16(NAN))));
  EXPECT_EQ(kernels::Bf16ToFloat(0x3fc0), 1.5F);
}

TEST(Bf16PackingTest, PanelsHoldEachOutputColumnsPairOfInputs) {
  constexpr int kOut = 128;
  constexpr int kIn = 6;
  std::vector<float> w(kOut * kIn);
  for (int j = 0; j < kOut; ++j) {
    // Distinct for every (column, input) and exact in bf16: 3 bits of mantissa, one binade each.
    for (int k = 0; k < kIn; ++k) w[j * kIn + k] = std::ldexp(1.0F + k / 8.0F, j - kOut / 2);
  }
  std::vector<std::uint16_t> packed(kernels::Bf16PackedElements(kOut, kIn));
  kernels::PackBf16Weights(w.data(), kOut, kIn, packed.data());
  for (int panel = 0; panel < kOut / kernels::kBf16PanelColumns; ++panel) {
    for (int p = 0; p < kIn / 2; ++p) {
      for (int g = 0; g < 4; ++g) {
        for (int j = 0; j < 16; ++j) {
          for (int e = 0; e < 2; ++e) {
            const std::size_t i =
                ((static_cast<std::size_t>(panel) * (kIn / 2) + p) * 4 + g) * 32 + 2 * j + e;
            const int column = panel * kernels::kBf16PanelColumns + 16 * g + j;
            ASSERT_EQ(kernels::Bf16ToFloat(packed[i]), w[column * kIn + 2 * p + e])
                << "panel " << panel << " pair " << p << " group " << g << " column " << j;
          }
        }
      }
    }
  }
}

// Points per object: one, fewer than a register block, several blocks with a remainder, exactly
// one point block, a partial second block, two full blocks.
class Bf16KernelTest : public ::testing::TestWithParam<int> {};

// The BF16 kernel's pooled features against the FP32 AVX-512 kernel's within the bounds above;
// returns the FP32 ones.
RowMatrixXf ExpectBf16AgreesWithFp32(const Bf16PointNet& net, const SceneFeatures& scene) {
  const RowMatrixXf fp32 = Pool(kernels::KernelsFor(InstructionSet::kAvx512), net, scene);
  const RowMatrixXf bf16 =
      Pool(kernels::KernelsFor(InstructionSet::kAvx512, Precision::kBf16), net, scene);
  const Agreement a = Compare(bf16, fp32);
  EXPECT_GE(a.min_cosine, kMinPooledCosine);
  EXPECT_LE(a.max_normwise_error, kMaxNormwiseError);
  return fp32;
}

TEST_P(Bf16KernelTest, AgreesWithTheFp32KernelWithinBf16Rounding) {
  SKIP_WITHOUT_BF16();
  const int num_points = GetParam();
  const Bf16PointNet net(5);
  const SceneFeatures scene =
      testing::RandomScene(12, 7, num_points, 8, Eigen::Vector3f(10.0F, -4.0F, 1.0F));
  const RowMatrixXf fp32 = ExpectBf16AgreesWithFp32(net, scene);
  EXPECT_GT(fp32.cwiseAbs().maxCoeff(), 0.1F);  // the comparison is not between zeros
}

TEST_P(Bf16KernelTest, MatchesAScalarEmulationOfItsArithmetic) {
  SKIP_WITHOUT_BF16();
  const int num_points = GetParam();
  const Bf16PointNet net(9);
  const SceneFeatures scene = testing::RandomScene(4, 5, num_points, 8);
  const RowMatrixXf bf16 =
      Pool(kernels::KernelsFor(InstructionSet::kAvx512, Precision::kBf16), net, scene);
  const RowMatrixXf emulated = EmulatedBf16Pool(net.weights, scene);
  EXPECT_LE(Compare(bf16, emulated).max_normwise_error, kMaxEmulationError);
}

INSTANTIATE_TEST_SUITE_P(PointCounts, Bf16KernelTest,
                         ::testing::Values(1, 5, 7, 50, kernels::kPointBlockRows, 300, 512));

TEST(Bf16KernelTest, AgreesWithTheFp32KernelOnARealSizedScene) {
  SKIP_WITHOUT_BF16();
  const Bf16PointNet net(1);
  const SceneFeatures scene =
      testing::RandomScene(30, 30, 512, 8, Eigen::Vector3f(2.0F, 3.0F, 0.F));
  ExpectBf16AgreesWithFp32(net, scene);
}

// --- the model's precision ----------------------------------------------------------------------

ModelWeights ModelTestWeights(int num_points) {
  RandomInitOptions options;
  options.seed = 17;
  options.vocab_size = 9;
  options.num_points = num_points;
  return RandomInitWeights(options);
}

ModelOptions WithPrecision(Precision precision, int threads = 1) {
  ModelOptions options;
  options.precision = precision;
  options.threads = threads;
  return options;
}

std::unique_ptr<SgalignerModel> ModelWith(const ModelOptions& options, int num_points) {
  StatusOr<std::unique_ptr<SgalignerModel>> model =
      SgalignerModel::FromWeights(ModelTestWeights(num_points), options);
  EXPECT_TRUE(model.ok()) << model.status().ToString();
  return model.ok() ? std::move(model).value() : nullptr;
}

TEST(ModelPrecisionTest, Fp32IsTheDefault) {
  const auto model = ModelWith(ModelOptions{}, 16);
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->precision(), Precision::kFp32);
}

TEST(ModelPrecisionTest, Bf16RunsWhereTheCpuHasItAndIsRefusedElsewhere) {
  StatusOr<std::unique_ptr<SgalignerModel>> model =
      SgalignerModel::FromWeights(ModelTestWeights(16), WithPrecision(Precision::kBf16));
  if (kernels::CpuSupports(Precision::kBf16)) {
    ASSERT_TRUE(model.ok()) << model.status().ToString();
    EXPECT_EQ((*model)->precision(), Precision::kBf16);
    EXPECT_EQ((*model)->instruction_set(), InstructionSet::kAvx512);
  } else {
    ASSERT_FALSE(model.ok());
    EXPECT_EQ(model.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_NE(model.status().message().find("AVX512-BF16"), std::string::npos)
        << model.status().ToString();
  }
}

TEST(ModelPrecisionTest, Bf16WithAnInstructionSetOtherThanAvx512IsRefused) {
  // On any CPU: the bf16 encoder is AVX-512 code, so forcing the AVX2 or baseline kernels with
  // it cannot be honoured.
  for (const InstructionSet isa : {InstructionSet::kBaseline, InstructionSet::kAvx2}) {
    ModelOptions options = WithPrecision(Precision::kBf16);
    options.instruction_set = isa;
    StatusOr<std::unique_ptr<SgalignerModel>> model =
        SgalignerModel::FromWeights(ModelTestWeights(16), options);
    ASSERT_FALSE(model.ok()) << kernels::InstructionSetName(isa);
    EXPECT_EQ(model.status().code(), StatusCode::kInvalidArgument);
  }
}

// Per-object cosine of each row of a to the same row of b, the smallest.
float MinRowCosine(const RowMatrixXf& a, const RowMatrixXf& b) { return Compare(a, b).min_cosine; }

class ModelBf16EmbeddingTest : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(ModelBf16EmbeddingTest, JointAndObjectEmbeddingsStayWithinCosine0999OfFp32) {
  SKIP_WITHOUT_BF16();
  const auto [num_objects, num_points] = GetParam();
  const auto fp32 = ModelWith(WithPrecision(Precision::kFp32), num_points);
  const auto bf16 = ModelWith(WithPrecision(Precision::kBf16), num_points);
  ASSERT_NE(fp32, nullptr);
  ASSERT_NE(bf16, nullptr);
  const SceneFeatures scene = testing::RandomScene(8, num_objects, num_points, 9);
  SceneEmbeddings e32;
  SceneEmbeddings e16;
  ASSERT_TRUE(fp32->Embed(scene, scene.centre, Modalities::All(), &e32).ok());
  ASSERT_TRUE(bf16->Embed(scene, scene.centre, Modalities::All(), &e16).ok());
  EXPECT_GE(MinRowCosine(e16.joint, e32.joint), kMinEmbeddingCosine);
  EXPECT_GE(MinRowCosine(e16.of(Modality::kObject), e32.of(Modality::kObject)),
            kMinEmbeddingCosine);
  // Only the object encoder changes arithmetic.
  EXPECT_EQ(e16.of(Modality::kStructure), e32.of(Modality::kStructure));
  EXPECT_EQ(e16.of(Modality::kAttribute), e32.of(Modality::kAttribute));
}

INSTANTIATE_TEST_SUITE_P(ScenesOfObjectsAndPoints, ModelBf16EmbeddingTest,
                         ::testing::Values(std::make_tuple(30, 512), std::make_tuple(3, 1),
                                           std::make_tuple(11, 7), std::make_tuple(6, 300)));

TEST(ModelBf16EmbeddingTest, DoesNotDependOnTheNumberOfThreads) {
  SKIP_WITHOUT_BF16();
  const auto one = ModelWith(WithPrecision(Precision::kBf16, 1), 64);
  const auto three = ModelWith(WithPrecision(Precision::kBf16, 3), 64);
  ASSERT_NE(one, nullptr);
  ASSERT_NE(three, nullptr);
  const SceneFeatures scene = testing::RandomScene(3, 10, 64, 9);
  SceneEmbeddings a;
  SceneEmbeddings b;
  ASSERT_TRUE(one->Embed(scene, scene.centre, Modalities::All(), &a).ok());
  ASSERT_TRUE(three->Embed(scene, scene.centre, Modalities::All(), &b).ok());
  EXPECT_EQ(a.joint, b.joint);
}

}  // namespace
}  // namespace sgalign::model

// The SIMD variants of the object encoder's kernels against the baseline variant and against
// the plain reference implementation (layers.h), on random inputs.
#include "sgalign/model/encoder_kernels.h"

#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/model/layers.h"
#include "sgalign/model/random_init.h"
#include "tests/model/model_test_util.h"

namespace sgalign::model {
namespace {

using kernels::InstructionSet;

struct RandomPointNet {
  ModelWeights weights;
  RowMatrixXf first_t;
  explicit RandomPointNet(std::uint64_t seed) {
    RandomInitOptions options;
    options.seed = seed;
    weights = RandomInitWeights(options);
    first_t = weights.point_mlp[0].weight.transpose();
  }
  kernels::PointMlpView View() const {
    const auto& m = weights.point_mlp;
    return {first_t.data(), m[0].bias.data(), m[1].weight.data(),
            m[1].bias.data(), m[2].weight.data(), m[2].bias.data()};
  }
};

RowMatrixXf Pool(InstructionSet isa, const RandomPointNet& net, const SceneFeatures& scene) {
  RowMatrixXf pooled(scene.num_objects(), kernels::kHidden2);
  std::vector<float> scratch(kernels::PointMlpScratchFloats(scene.num_points));
  const float origin[3] = {scene.centre.x(), scene.centre.y(), scene.centre.z()};
  kernels::KernelsFor(isa).pool_object_features(net.View(), scene.points.data(),
                                                scene.num_objects(), scene.num_points, origin,
                                                pooled.data(), scratch.data());
  return pooled;
}

// Point counts below one block, exactly one block, and a partial last block.
class KernelPointCountTest : public ::testing::TestWithParam<int> {};

TEST_P(KernelPointCountTest, BaselineMatchesTheReferenceImplementation) {
  const RandomPointNet net(3);
  const SceneFeatures scene = testing::RandomScene(11, 5, GetParam(), 8);
  RowMatrixXf reference(scene.num_objects(), kernels::kHidden2);
  PointMlpMaxPoolReference(net.weights.point_mlp, scene.points, scene.num_points, scene.centre,
                           reference);
  const RowMatrixXf pooled = Pool(InstructionSet::kBaseline, net, scene);
  EXPECT_LE((pooled - reference).cwiseAbs().maxCoeff(), 1e-5F);
  EXPECT_GT(reference.cwiseAbs().maxCoeff(), 0.1F);  // the comparison is not between zeros
}

INSTANTIATE_TEST_SUITE_P(PointCounts, KernelPointCountTest,
                         ::testing::Values(1, 50, kernels::kPointBlockRows, 300, 512));

// (variant, points per object)
class SimdVariantTest : public ::testing::TestWithParam<std::tuple<InstructionSet, int>> {};

TEST_P(SimdVariantTest, MatchesBaselineWithin1e5) {
  const auto [isa, num_points] = GetParam();
  if (!kernels::CpuSupports(isa)) {
    GTEST_SKIP() << "this CPU cannot run " << kernels::InstructionSetName(isa);
  }
  const RandomPointNet net(5);
  const SceneFeatures scene = testing::RandomScene(12, 7, num_points, 8,
                                                   Eigen::Vector3f(10.0F, -4.0F, 1.0F));
  const RowMatrixXf baseline = Pool(InstructionSet::kBaseline, net, scene);
  const RowMatrixXf pooled = Pool(isa, net, scene);
  EXPECT_LE((pooled - baseline).cwiseAbs().maxCoeff(), 1e-5F);
  EXPECT_GT(baseline.cwiseAbs().maxCoeff(), 0.1F);
}

INSTANTIATE_TEST_SUITE_P(
    VariantsAndPointCounts, SimdVariantTest,
    ::testing::Combine(::testing::Values(InstructionSet::kAvx2, InstructionSet::kAvx512),
                       ::testing::Values(1, 50, kernels::kPointBlockRows, 300, 512)),
    [](const ::testing::TestParamInfo<SimdVariantTest::ParamType>& param_info) {
      return std::string(kernels::InstructionSetName(std::get<0>(param_info.param))) + "_" +
             std::to_string(std::get<1>(param_info.param)) + "points";
    });

TEST(KernelGemmTest, EverySimdVariantMatchesBaselineWithin1e5) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(-1.0F, 1.0F);
  const int m = 37;
  const int k = 128;
  const int n = 256;
  RowMatrixXf a(m, k);
  RowMatrixXf b(n, k);
  for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = unit(rng) / 8.0F;
  for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = unit(rng) / 8.0F;
  const RowMatrixXf expected = a * b.transpose();
  for (const InstructionSet isa : {InstructionSet::kBaseline, InstructionSet::kAvx2,
                                   InstructionSet::kAvx512}) {
    if (!kernels::CpuSupports(isa)) continue;
    RowMatrixXf c(m, n);
    kernels::KernelsFor(isa).gemm_abt(a.data(), b.data(), c.data(), m, k, n);
    EXPECT_LE((c - expected).cwiseAbs().maxCoeff(), 1e-5F) << kernels::InstructionSetName(isa);
  }
}

TEST(KernelDispatchTest, BestInstructionSetIsSupportedAndBaselineAlwaysIs) {
  EXPECT_TRUE(kernels::CpuSupports(InstructionSet::kBaseline));
  EXPECT_TRUE(kernels::CpuSupports(kernels::BestInstructionSet()));
  for (const InstructionSet isa : {InstructionSet::kBaseline, InstructionSet::kAvx2,
                                   InstructionSet::kAvx512}) {
    EXPECT_EQ(kernels::KernelsFor(isa).isa, isa);
  }
}

}  // namespace
}  // namespace sgalign::model

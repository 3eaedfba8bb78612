// Every layer against values computed by hand from its definition (method.md section 3,
// docs/model-format.md), with explicit tolerances.
#include "sgalign/model/layers.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sgalign/model/encoder_kernels.h"

namespace sgalign::model {
namespace {

constexpr float kTol = 1e-6F;

RowMatrixXf Rows(int rows, int cols, std::initializer_list<float> values) {
  RowMatrixXf m(rows, cols);
  auto it = values.begin();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m(r, c) = *it++;
  }
  return m;
}

TEST(LinearTest, ComputesXTimesWTransposedPlusBias) {
  LinearWeights layer;
  layer.weight = Rows(3, 2, {1, 2, 3, 4, 5, 6});  // [out 3, in 2] as PyTorch stores it
  layer.bias.resize(3);
  layer.bias << 0.5F, -1.0F, 0.0F;
  const RowMatrixXf x = Rows(2, 2, {1, -1, 2, 0.5F});
  RowMatrixXf y(2, 3);
  ApplyLinear(layer, x, y);
  // Row 0: [1-2+0.5, 3-4-1, 5-6]; row 1: [2+1+0.5, 6+2-1, 10+3].
  EXPECT_TRUE(y.isApprox(Rows(2, 3, {-0.5F, -2, -1, 3.5F, 7, 13}), kTol)) << y;
}

TEST(EluTest, KeepsPositivesAndMapsNegativesToExpMinusOne) {
  RowMatrixXf x = Rows(1, 4, {-1, 0, 2, -0.001F});
  ApplyElu(x);
  EXPECT_NEAR(x(0, 0), std::exp(-1.0F) - 1.0F, kTol);
  EXPECT_EQ(x(0, 1), 0.0F);
  EXPECT_EQ(x(0, 2), 2.0F);
  EXPECT_NEAR(x(0, 3), -0.00099950017F, 1e-9F);  // expm1, exact near 0
}

TEST(NormaliseRowsTest, GivesUnitRowsAndLeavesZeroRowsZero) {
  RowMatrixXf x = Rows(2, 2, {3, 4, 0, 0});
  NormaliseRows(x);
  EXPECT_NEAR(x(0, 0), 0.6F, kTol);
  EXPECT_NEAR(x(0, 1), 0.8F, kTol);
  EXPECT_EQ(x(1, 0), 0.0F);  // divided by eps 1e-12, not by 0
  EXPECT_EQ(x(1, 1), 0.0F);
}

// The smallest hand-computable PointNet: most weights are zero, so every activation can be
// followed on paper. Full-size layers, because the SIMD kernels are specialised for them.
struct HandPointNet {
  LinearWeights mlp[3];
  RowMatrixXf first_t;  // [3, 64]
  HandPointNet() {
    mlp[0].weight = RowMatrixXf::Zero(64, 3);
    mlp[0].bias = Eigen::RowVectorXf::Zero(64);
    mlp[1].weight = RowMatrixXf::Zero(128, 64);
    mlp[1].bias = Eigen::RowVectorXf::Zero(128);
    mlp[2].weight = RowMatrixXf::Zero(256, 128);
    mlp[2].bias = Eigen::RowVectorXf::Zero(256);
    mlp[0].weight(0, 0) = 1.0F;   // h0_0 = ReLU(x)
    mlp[0].weight(1, 1) = -1.0F;  // h0_1 = ReLU(-y)
    mlp[0].bias(2) = 0.5F;        // h0_2 = 0.5
    mlp[1].weight(0, 0) = 1.0F;   // h1_0 = ReLU(h0_0 + h0_1 - 0.25)
    mlp[1].weight(0, 1) = 1.0F;
    mlp[1].bias(0) = -0.25F;
    mlp[1].weight(1, 2) = 2.0F;   // h1_1 = 1
    mlp[2].weight(0, 0) = 1.0F;   // h2_0 = h1_0
    mlp[2].weight(1, 1) = -1.0F;  // h2_1 = ReLU(-1 + 0.5) = 0
    mlp[2].bias(1) = 0.5F;
    mlp[2].weight(2, 0) = -1.0F;  // h2_2 = ReLU(3 - h1_0)
    mlp[2].bias(2) = 3.0F;
    first_t = mlp[0].weight.transpose();
  }
  kernels::PointMlpView View() const {
    return {first_t.data(),        mlp[0].bias.data(), mlp[1].weight.data(),
            mlp[1].bias.data(),    mlp[2].weight.data(), mlp[2].bias.data()};
  }
};

// Two objects of two points, origin (1, 1, 0):
//   object 0: (3,1,0) -> x=2,y=0  -> h1_0 = 1.75, h2_2 = 1.25
//             (1,-2,5) -> x=0,y=-3 -> h1_0 = 2.75, h2_2 = 0.25   => pooled [2.75, 0, 1.25, 0...]
//   object 1: (0,1,0) -> x=-1,y=0 -> h1_0 = 0,    h2_2 = 3
//             (1.5,1.5,0) -> x=y=0.5 -> h1_0 = 0.25, h2_2 = 2.75 => pooled [0.25, 0, 3, 0...]
RowMatrixXf HandPoints() { return Rows(4, 3, {3, 1, 0, 1, -2, 5, 0, 1, 0, 1.5F, 1.5F, 0}); }
RowMatrixXf HandPooled() {
  RowMatrixXf expected = RowMatrixXf::Zero(2, 256);
  expected.row(0).head(3) << 2.75F, 0.0F, 1.25F;
  expected.row(1).head(3) << 0.25F, 0.0F, 3.0F;
  return expected;
}

TEST(PointMlpMaxPoolTest, ReferenceMatchesTheHandComputedPointNet) {
  const HandPointNet net;
  RowMatrixXf pooled(2, 256);
  PointMlpMaxPoolReference(net.mlp, HandPoints(), 2, Eigen::Vector3f(1, 1, 0), pooled);
  EXPECT_LE((pooled - HandPooled()).cwiseAbs().maxCoeff(), kTol);
}

TEST(PointMlpMaxPoolTest, EveryKernelVariantMatchesTheHandComputedPointNet) {
  const HandPointNet net;
  const RowMatrixXf points = HandPoints();
  const float origin[3] = {1, 1, 0};
  for (const auto isa : {kernels::InstructionSet::kBaseline, kernels::InstructionSet::kAvx2,
                         kernels::InstructionSet::kAvx512}) {
    if (!kernels::CpuSupports(isa)) continue;
    RowMatrixXf pooled(2, 256);
    std::vector<float> scratch(kernels::PointMlpScratchFloats(2));
    kernels::KernelsFor(isa).pool_object_features(net.View(), points.data(), 2, 2, origin,
                                                  pooled.data(), scratch.data());
    EXPECT_LE((pooled - HandPooled()).cwiseAbs().maxCoeff(), kTol)
        << kernels::InstructionSetName(isa);
  }
}

// The 3-node graph of the GAT tests: edges 0->1, 2->1, 1->2 and a self-loop 1->1 that GATConv
// removes before adding its own; incoming sets with self-loops: 0:{0}, 1:{0,2,1}, 2:{1,2}.
const std::vector<std::array<std::int32_t, 2>> kHandEdges = {{0, 1}, {2, 1}, {1, 2}, {1, 1}};

TEST(IncomingEdgesTest, DropsGivenSelfLoopsAndAddsOnePerNode) {
  IncomingEdges graph;
  ASSERT_TRUE(BuildIncomingEdges(3, kHandEdges, &graph).ok());
  EXPECT_EQ(graph.offsets, (std::vector<std::int32_t>{0, 1, 4, 6}));
  EXPECT_EQ(graph.sources, (std::vector<std::int32_t>{0, 0, 2, 1, 1, 2}));
}

TEST(IncomingEdgesTest, KeepsDuplicateEdges) {
  IncomingEdges graph;
  ASSERT_TRUE(BuildIncomingEdges(2, std::vector<std::array<std::int32_t, 2>>{{0, 1}, {0, 1}},
                                 &graph).ok());
  EXPECT_EQ(graph.sources, (std::vector<std::int32_t>{0, 0, 0, 1}));
}

TEST(IncomingEdgesTest, EdgeOutsideTheGraphIsNamed) {
  IncomingEdges graph;
  const Status s =
      BuildIncomingEdges(3, std::vector<std::array<std::int32_t, 2>>{{0, 1}, {3, 0}}, &graph);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), ::testing::HasSubstr("edge 1 (3 -> 0)"));
}

// Softmax of a few logits, written out.
std::vector<float> Softmax(std::initializer_list<float> logits) {
  float sum = 0.0F;
  for (const float l : logits) sum += std::exp(l);
  std::vector<float> out;
  for (const float l : logits) out.push_back(std::exp(l) / sum);
  return out;
}

float LeakyRelu(float v) { return v > 0.0F ? v : 0.2F * v; }

TEST(GatTest, MatchesTheHandComputedThreeNodeGraph) {
  // Input dimension 1. lin: head 0 channel 0 = x, head 0 channel 1 = 3x, head 1 channel 0 = -2x.
  GatWeights layer;
  layer.lin = RowMatrixXf::Zero(256, 1);
  layer.lin(0, 0) = 1.0F;
  layer.lin(1, 0) = 3.0F;
  layer.lin(128, 0) = -2.0F;
  layer.att_src = RowMatrixXf::Zero(2, 128);
  layer.att_dst = RowMatrixXf::Zero(2, 128);
  layer.att_src(0, 0) = 0.5F;
  layer.att_dst(0, 0) = 1.0F;
  layer.att_src(1, 0) = -1.0F;
  layer.att_dst(1, 0) = 0.25F;
  layer.bias = Eigen::RowVectorXf::Zero(256);
  layer.bias(0) = 0.1F;
  layer.bias(128) = -0.2F;
  const RowMatrixXf x = Rows(3, 1, {1, 2, -1});
  // x' head 0 ch 0: [1, 2, -1]; ch 1: [3, 6, -3]; head 1 ch 0: [-2, -4, 2].
  // alpha_src h0 = 0.5 x' = [0.5, 1, -0.5], alpha_dst h0 = [1, 2, -1];
  // alpha_src h1 = -x'    = [2, 4, -2],     alpha_dst h1 = 0.25 x' = [-0.5, -1, 0.5].
  IncomingEdges graph;
  ASSERT_TRUE(BuildIncomingEdges(3, kHandEdges, &graph).ok());
  GatScratch scratch;
  RowMatrixXf out(3, 256);
  ApplyGat(layer, graph, x, &scratch, out);

  RowMatrixXf expected = RowMatrixXf::Zero(3, 256);
  // Node 0: only its self-loop, weight 1.
  expected(0, 0) = 1.0F;
  expected(0, 1) = 3.0F;
  expected(0, 128) = -2.0F;
  // Node 1, head 0, sources (0, 2, 1): logits 0.5+2, -0.5+2, 1+2.
  const auto a1h0 = Softmax({LeakyRelu(2.5F), LeakyRelu(1.5F), LeakyRelu(3.0F)});
  expected(1, 0) = a1h0[0] * 1 + a1h0[1] * -1 + a1h0[2] * 2;
  expected(1, 1) = 3.0F * expected(1, 0);
  // Node 1, head 1: logits 2-1, -2-1 (negative: x 0.2), 4-1.
  const auto a1h1 = Softmax({LeakyRelu(1.0F), LeakyRelu(-3.0F), LeakyRelu(3.0F)});
  expected(1, 128) = a1h1[0] * -2 + a1h1[1] * 2 + a1h1[2] * -4;
  // Node 2, head 0, sources (1, 2): logits 1-1 = 0, -0.5-1 = -1.5.
  const auto a2h0 = Softmax({LeakyRelu(0.0F), LeakyRelu(-1.5F)});
  expected(2, 0) = a2h0[0] * 2 + a2h0[1] * -1;
  expected(2, 1) = 3.0F * expected(2, 0);
  // Node 2, head 1: logits 4+0.5, -2+0.5.
  const auto a2h1 = Softmax({LeakyRelu(4.5F), LeakyRelu(-1.5F)});
  expected(2, 128) = a2h1[0] * -4 + a2h1[1] * 2;
  expected.col(0).array() += 0.1F;
  expected.col(128).array() -= 0.2F;

  EXPECT_LE((out - expected).cwiseAbs().maxCoeff(), 1e-6F) << out.leftCols(2) << "\n"
                                                           << out.col(128);
}

TEST(GatTest, DuplicateEdgeCountsTwiceInTheSoftmax) {
  GatWeights layer;
  layer.lin = RowMatrixXf::Zero(256, 1);
  layer.lin(0, 0) = 1.0F;
  layer.att_src = RowMatrixXf::Zero(2, 128);
  layer.att_dst = RowMatrixXf::Zero(2, 128);
  layer.bias = Eigen::RowVectorXf::Zero(256);
  const RowMatrixXf x = Rows(2, 1, {4, 1});
  IncomingEdges graph;
  ASSERT_TRUE(BuildIncomingEdges(2, std::vector<std::array<std::int32_t, 2>>{{0, 1}, {0, 1}},
                                 &graph).ok());
  GatScratch scratch;
  RowMatrixXf out(2, 256);
  ApplyGat(layer, graph, x, &scratch, out);
  // All logits 0: node 1 averages sources (0, 0, 1) -> (4 + 4 + 1) / 3.
  EXPECT_NEAR(out(1, 0), 3.0F, 1e-6F);
}

TEST(ModalityWeightsTest, SoftmaxOverTheEnabledModalitiesOnly) {
  const Eigen::Vector4f logits(1.0F, 2.0F, 0.0F, -1.0F);
  const auto ps = ModalityWeights(logits, Modalities::Parse("P,S").value());
  const float e1 = std::exp(1.0F);
  const float e2 = std::exp(2.0F);
  EXPECT_NEAR(ps[0], e1 / (e1 + e2), kTol);
  EXPECT_NEAR(ps[1], e2 / (e1 + e2), kTol);
  EXPECT_EQ(ps[2], 0.0F);
  EXPECT_EQ(ps[3], 0.0F);
  const auto all = ModalityWeights(Eigen::Vector4f::Ones(), Modalities::All());
  for (const float w : all) EXPECT_NEAR(w, 0.25F, kTol);
}

TEST(JointTest, ConcatenatesWeightedBlocksInPSRAOrderOfTheEnabledModalities) {
  const RowMatrixXf p = RowMatrixXf::Constant(2, 100, 1.0F);
  const RowMatrixXf r = RowMatrixXf::Constant(2, 100, 2.0F);
  const RowMatrixXf a = RowMatrixXf::Constant(2, 100, 3.0F);
  const Modalities enabled = Modalities::Parse("A,P,R").value();
  const std::array<float, 4> weights = {0.5F, 0.0F, 0.25F, 0.125F};
  RowMatrixXf joint(2, 300);
  ConcatenateJoint({&p, nullptr, &r, &a}, weights, enabled, joint);
  EXPECT_EQ(joint(1, 0), 0.5F);     // P block first
  EXPECT_EQ(joint(1, 99), 0.5F);
  EXPECT_EQ(joint(0, 100), 0.5F);   // then R: 0.25 * 2
  EXPECT_EQ(joint(0, 200), 0.375F); // then A: 0.125 * 3
  EXPECT_EQ(joint(1, 299), 0.375F);
}

}  // namespace
}  // namespace sgalign::model

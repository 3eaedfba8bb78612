#include "sgalign/model/random_init.h"

#include <cmath>

#include <gtest/gtest.h>

namespace sgalign::model {
namespace {

TEST(RandomInitTest, SameSeedGivesTheSameWeightsAndOtherSeedsDiffer) {
  RandomInitOptions a;
  a.seed = 1;
  RandomInitOptions b = a;
  b.seed = 2;
  EXPECT_EQ(RandomInitWeights(a).gat1.lin, RandomInitWeights(a).gat1.lin);
  EXPECT_NE(RandomInitWeights(a).point_mlp[1].weight, RandomInitWeights(b).point_mlp[1].weight);
}

TEST(RandomInitTest, RangesFollowPyTorchDefaults) {
  RandomInitOptions options;
  options.vocab_size = 164;
  const ModelWeights w = RandomInitWeights(options);
  // nn.Linear: U(-1/sqrt(in), 1/sqrt(in)) for weight and bias.
  const float linear_bound = 1.0F / std::sqrt(128.0F);
  EXPECT_LE(w.point_mlp[2].weight.cwiseAbs().maxCoeff(), linear_bound);
  EXPECT_GT(w.point_mlp[2].weight.cwiseAbs().maxCoeff(), 0.9F * linear_bound);
  EXPECT_LE(w.attribute.bias.cwiseAbs().maxCoeff(), 1.0F / std::sqrt(164.0F));
  // Roughly centred.
  EXPECT_LT(std::abs(w.point_mlp[2].weight.mean()), 0.05F * linear_bound);
  // GATConv: glorot on lin, zero bias.
  const float glorot = std::sqrt(6.0F / (256.0F + 256.0F));
  EXPECT_LE(w.gat2.lin.cwiseAbs().maxCoeff(), glorot);
  EXPECT_GT(w.gat2.lin.cwiseAbs().maxCoeff(), 0.9F * glorot);
  EXPECT_EQ(w.gat1.bias.cwiseAbs().maxCoeff(), 0.0F);
  EXPECT_EQ(w.modality_logits, Eigen::Vector4f::Ones());
}

TEST(RandomInitTest, MetadataRecordsTheOptions) {
  RandomInitOptions options;
  options.seed = 17;
  options.num_points = 256;
  options.vocabulary = "attributes-v1.txt";
  const SafetensorsFile file = RandomInitWeights(options).ToSafetensors();
  EXPECT_EQ(file.metadata.at("num_points"), "256");
  EXPECT_EQ(file.metadata.at("vocabulary"), "attributes-v1.txt");
  EXPECT_EQ(file.metadata.at("structure_edges"), "relationships");
  EXPECT_EQ(file.metadata.at("training"), R"({"init": "random", "seed": 17})");
}

TEST(RandomInitTest, InvalidOptionsAreRefused) {
  RandomInitOptions options;
  options.vocab_size = 0;
  EXPECT_EQ(WriteRandomInitModel("unused.safetensors", options).code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign::model

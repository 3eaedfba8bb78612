#include "sgalign/model/model_weights.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sgalign/model/random_init.h"
#include "tests/model/model_test_util.h"

namespace sgalign::model {
namespace {

using ::testing::HasSubstr;

SafetensorsFile ValidFile(int vocab_size = 12) {
  RandomInitOptions options;
  options.seed = 4;
  options.vocab_size = vocab_size;
  return RandomInitWeights(options).ToSafetensors();
}

TEST(ModelWeightsTest, EveryContractTensorIsWrittenWithItsShape) {
  const SafetensorsFile file = ValidFile(12);
  EXPECT_EQ(file.tensors.size(), 23U);
  const std::map<std::string, std::vector<std::int64_t>> expected = {
      {"object_encoder.mlp.0.weight", {64, 3}},     {"object_encoder.mlp.0.bias", {64}},
      {"object_encoder.mlp.1.weight", {128, 64}},   {"object_encoder.mlp.1.bias", {128}},
      {"object_encoder.mlp.2.weight", {256, 128}},  {"object_encoder.mlp.2.bias", {256}},
      {"object_encoder.head.weight", {100, 256}},   {"object_encoder.head.bias", {100}},
      {"structure_encoder.gat1.lin.weight", {256, 3}},
      {"structure_encoder.gat1.att_src", {2, 128}}, {"structure_encoder.gat1.att_dst", {2, 128}},
      {"structure_encoder.gat1.bias", {256}},
      {"structure_encoder.gat2.lin.weight", {256, 256}},
      {"structure_encoder.gat2.att_src", {2, 128}}, {"structure_encoder.gat2.att_dst", {2, 128}},
      {"structure_encoder.gat2.bias", {256}},
      {"structure_encoder.head.weight", {100, 256}}, {"structure_encoder.head.bias", {100}},
      {"relationship_encoder.weight", {100, 41}},   {"relationship_encoder.bias", {100}},
      {"attribute_encoder.weight", {100, 12}},      {"attribute_encoder.bias", {100}},
      {"fusion.modality_logits", {4}}};
  for (const auto& [name, shape] : expected) {
    ASSERT_EQ(file.tensors.count(name), 1U) << name;
    EXPECT_EQ(file.tensors.at(name).shape, shape) << name;
  }
  EXPECT_EQ(file.metadata.at("format"), "sgalign-model");
  EXPECT_EQ(file.metadata.at("format_version"), "1");
  EXPECT_EQ(file.metadata.at("variant"), "sgaligner");
  EXPECT_EQ(file.metadata.at("vocab_size"), "12");
  EXPECT_EQ(file.metadata.at("modalities"), "P,S,R,A");
}

TEST(ModelWeightsTest, FileRoundTripGivesTheSameWeights) {
  testing::TempDir dir;
  RandomInitOptions options;
  options.seed = 9;
  options.vocab_size = 7;
  const ModelWeights original = RandomInitWeights(options);
  ASSERT_TRUE(SaveModelWeights(dir.path() / "m.safetensors", original).ok());
  StatusOr<ModelWeights> loaded = LoadModelWeights(dir.path() / "m.safetensors");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->info.vocab_size, 7);
  EXPECT_EQ(loaded->info.num_points, 512);
  EXPECT_EQ(loaded->info.structure_edges, "relationships");
  EXPECT_EQ(loaded->gat2.lin, original.gat2.lin);
  EXPECT_EQ(loaded->attribute.weight, original.attribute.weight);
  EXPECT_EQ(loaded->point_mlp[2].bias, original.point_mlp[2].bias);
  EXPECT_EQ(loaded->modality_logits, original.modality_logits);
}

TEST(ModelWeightsTest, MissingTensorsAreNamed) {
  SafetensorsFile file = ValidFile();
  file.tensors.erase("structure_encoder.gat2.att_dst");
  file.tensors.erase("object_encoder.head.bias");
  StatusOr<ModelWeights> w = ModelWeights::FromSafetensors(file);
  ASSERT_FALSE(w.ok());
  EXPECT_THAT(w.status().message(), HasSubstr("'structure_encoder.gat2.att_dst'"));
  EXPECT_THAT(w.status().message(), HasSubstr("'object_encoder.head.bias'"));
}

TEST(ModelWeightsTest, ExtraTensorIsNamed) {
  SafetensorsFile file = ValidFile();
  file.tensors["object_encoder.bn.0.running_mean"] = {{64}, std::vector<float>(64, 0.0F)};
  StatusOr<ModelWeights> w = ModelWeights::FromSafetensors(file);
  ASSERT_FALSE(w.ok());
  EXPECT_THAT(w.status().message(), HasSubstr("unexpected tensor 'object_encoder.bn.0.running_mean'"));
}

TEST(ModelWeightsTest, MisShapedTensorIsNamedWithBothShapes) {
  SafetensorsFile file = ValidFile();
  // Transposed, as a writer forgetting PyTorch's [out, in] layout would store it.
  file.tensors["object_encoder.mlp.1.weight"].shape = {64, 128};
  StatusOr<ModelWeights> w = ModelWeights::FromSafetensors(file);
  ASSERT_FALSE(w.ok());
  EXPECT_THAT(w.status().message(),
              HasSubstr("'object_encoder.mlp.1.weight' has shape [64, 128], expected [128, 64]"));
}

TEST(ModelWeightsTest, VocabularySizeComesFromTheAttributeEncoderAndMustMatchMetadata) {
  SafetensorsFile file = ValidFile(12);
  file.metadata["vocab_size"] = "164";
  StatusOr<ModelWeights> w = ModelWeights::FromSafetensors(file);
  ASSERT_FALSE(w.ok());
  EXPECT_THAT(w.status().message(), HasSubstr("\"vocab_size\" = 164 disagrees"));

  file.metadata.erase("vocab_size");
  w = ModelWeights::FromSafetensors(file);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(w->info.vocab_size, 12);
}

TEST(ModelWeightsTest, WrongFormatOrVersionIsRefused) {
  SafetensorsFile file = ValidFile();
  file.metadata["format"] = "something-else";
  EXPECT_THAT(ModelWeights::FromSafetensors(file).status().message(),
              HasSubstr("not an sgalign-model file"));
  file = ValidFile();
  file.metadata["format_version"] = "2";
  EXPECT_EQ(ModelWeights::FromSafetensors(file).status().code(), StatusCode::kUnimplemented);
  file = ValidFile();
  file.metadata["variant"] = "pct";
  EXPECT_EQ(ModelWeights::FromSafetensors(file).status().code(), StatusCode::kUnimplemented);
  file = ValidFile();
  file.metadata["structure_edges"] = "knn";
  EXPECT_FALSE(ModelWeights::FromSafetensors(file).ok());
  file = ValidFile();
  file.metadata["structure_root"] = "origin";
  EXPECT_THAT(ModelWeights::FromSafetensors(file).status().message(), HasSubstr("structure_root"));
}

TEST(ModelWeightsTest, StructureRootIsReadFromMetadataAndWrittenBack) {
  SafetensorsFile file = ValidFile();
  StatusOr<ModelWeights> w = ModelWeights::FromSafetensors(file);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->info.structure_root, "");  // not recorded: the exported root as it is
  file.metadata["structure_root"] = "centroid";
  w = ModelWeights::FromSafetensors(file);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(w->info.structure_root, kCentroidRoot);
  EXPECT_EQ(w->ToSafetensors().metadata.at("structure_root"), "centroid");
}

TEST(ModelWeightsTest, TrainedModalitiesAreReadFromMetadata) {
  SafetensorsFile file = ValidFile();
  file.metadata["modalities"] = "P,S,R";
  StatusOr<ModelWeights> w = ModelWeights::FromSafetensors(file);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->info.trained.ToString(), "P,S,R");
  file.metadata["modalities"] = "P,X";
  EXPECT_FALSE(ModelWeights::FromSafetensors(file).ok());
}

TEST(ModelWeightsTest, NonFiniteWeightIsNamed) {
  SafetensorsFile file = ValidFile();
  file.tensors["relationship_encoder.bias"].values[3] = std::numeric_limits<float>::quiet_NaN();
  StatusOr<ModelWeights> w = ModelWeights::FromSafetensors(file);
  ASSERT_FALSE(w.ok());
  EXPECT_THAT(w.status().message(), HasSubstr("'relationship_encoder.bias'"));
}

TEST(ModelWeightsTest, LoadErrorsStartWithThePath) {
  testing::TempDir dir;
  SafetensorsFile file = ValidFile();
  file.tensors.erase("fusion.modality_logits");
  const auto path = dir.path() / "broken.safetensors";
  ASSERT_TRUE(WriteSafetensors(path, file).ok());
  StatusOr<ModelWeights> w = LoadModelWeights(path);
  ASSERT_FALSE(w.ok());
  EXPECT_THAT(w.status().message(), HasSubstr("broken.safetensors: missing tensor(s) "
                                              "'fusion.modality_logits'"));
}

}  // namespace
}  // namespace sgalign::model

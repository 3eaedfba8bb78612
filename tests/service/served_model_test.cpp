// Which model sgalign-server serves: an explicit file, the shipped model found in the search
// directories, or the random-init fallback; and the vocabulary that goes with it.
#include "service/server/served_model.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "sgalign/model/random_init.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign::service {
namespace {

namespace fs = std::filesystem;

class ServedModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sgalign-served-model-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "empty");
    fs::create_directories(dir_ / "models");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A model of `terms` attribute columns in models/, naming `vocab_name` in its metadata, and
  // (when write_vocab) that vocabulary next to it.
  void WriteModel(int terms, const std::string& vocab_name, bool write_vocab = true,
                  const char* variant = model::kModelVariant) {
    std::vector<AttributeTerm> list;
    for (int i = 0; i < terms; ++i) list.push_back({"color", "c" + std::to_string(i)});
    auto vocab = AttributeVocabulary::FromTerms(list);
    ASSERT_TRUE(vocab.ok());
    if (write_vocab) {
      ASSERT_TRUE(vocab->Save(dir_ / "models" / vocab_name).ok());
    }
    model::RandomInitOptions init;
    init.seed = 3;
    init.vocab_size = terms;
    init.vocabulary = vocab_name;
    init.variant = variant;
    const std::string_view file = std::string_view(variant) == model::kInvariantModelVariant
                                      ? kShippedInvariantModelFile
                                      : kShippedModelFile;
    ASSERT_TRUE(model::WriteRandomInitModel(dir_ / "models" / std::string(file), init).ok());
  }

  static void ExpectAligns(const AlignmentPipeline& pipeline) {
    SyntheticRoomConfig room;
    room.furniture = 6;
    room.density = 120.F;
    SyntheticPairConfig pair_config;
    const SyntheticPair pair = MakeSyntheticPair(MakeSyntheticRoom(room), room.width, pair_config);
    auto aligned = pipeline.Align(pair.source, pair.reference, AlignOptions{});
    ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
    EXPECT_FALSE(aligned->matches.empty());
  }

  fs::path dir_;
};

TEST_F(ServedModelTest, TheShippedModelIsFoundInTheSearchDirectoriesWithItsVocabulary) {
  WriteModel(4, "attributes-v1.txt");
  ModelSelection selection;
  selection.search_dirs = {dir_ / "empty", dir_ / "models"};
  auto served = LoadServedModel(selection, PipelineConfig{});
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  EXPECT_FALSE(served->random_init);
  EXPECT_EQ(fs::path(served->model_path).filename(), kShippedModelFile);
  EXPECT_EQ(fs::path(served->vocabulary_path).filename(), "attributes-v1.txt");
  ExpectAligns(*served->pipeline);
}

TEST_F(ServedModelTest, BothShippedModelsAreServedWithTheInvariantOneAsTheDefault) {
  WriteModel(4, "attributes-v1.txt");
  WriteModel(4, "attributes-v1.txt", true, model::kInvariantModelVariant);
  ModelSelection selection;
  selection.search_dirs = {dir_ / "empty", dir_ / "models"};
  auto served = LoadServedModel(selection, PipelineConfig{});
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  ASSERT_EQ(served->model_paths.size(), 2U);
  EXPECT_EQ(fs::path(served->model_paths[0]).filename(), kShippedInvariantModelFile);
  EXPECT_EQ(fs::path(served->model_paths[1]).filename(), kShippedModelFile);
  EXPECT_EQ(served->pipeline->model_variant(), model::kInvariantModelVariant);
  EXPECT_NE(served->Describe().find("default sgalign-inv"), std::string::npos)
      << served->Describe();
  // The invariant default refines its verified pairs with the paper-faithful model.
  EXPECT_EQ(fs::path(served->refinement_model_path).filename(), kShippedModelFile);
  EXPECT_NE(served->Describe().find("pose search with the similarities of"), std::string::npos)
      << served->Describe();
  ExpectAligns(*served->pipeline);
}

TEST_F(ServedModelTest, AListOfModelFilesServesEachWithTheFirstAsTheDefault) {
  WriteModel(4, "attributes-v1.txt");
  WriteModel(4, "attributes-v1.txt", true, model::kInvariantModelVariant);
  ModelSelection selection;
  selection.model = (dir_ / "models" / std::string(kShippedModelFile)).string() + "," +
                    (dir_ / "models" / std::string(kShippedInvariantModelFile)).string();
  auto served = LoadServedModel(selection, PipelineConfig{});
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  EXPECT_EQ(served->pipeline->model_variant(), model::kModelVariant);
  EXPECT_EQ(served->pipeline->model_variants().size(), 2U);

  selection.model += ",";
  EXPECT_EQ(LoadServedModel(selection, PipelineConfig{}).status().code(),
            StatusCode::kInvalidArgument);
  // Two files of one variant cannot both be served.
  selection.model = (dir_ / "models" / std::string(kShippedModelFile)).string() + "," +
                    (dir_ / "models" / std::string(kShippedModelFile)).string();
  EXPECT_EQ(LoadServedModel(selection, PipelineConfig{}).status().code(),
            StatusCode::kInvalidArgument);
}

TEST_F(ServedModelTest, TheVocabularyIsAlsoFoundInDataVocabBesideTheModelsFolder) {
  WriteModel(4, "attributes-v1.txt", /*write_vocab=*/false);
  auto vocab = AttributeVocabulary::FromTerms(
      {{"color", "c0"}, {"color", "c1"}, {"color", "c2"}, {"color", "c3"}});
  ASSERT_TRUE(vocab.ok());
  fs::create_directories(dir_ / "data" / "vocab");
  ASSERT_TRUE(vocab->Save(dir_ / "data" / "vocab" / "attributes-v1.txt").ok());
  ModelSelection selection;
  selection.search_dirs = {dir_ / "models"};
  auto served = LoadServedModel(selection, PipelineConfig{});
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  EXPECT_EQ(fs::path(served->vocabulary_path),
            fs::canonical(dir_ / "data" / "vocab" / "attributes-v1.txt"));
}

TEST_F(ServedModelTest, WithoutAShippedModelTheRandomInitModelIsServedAndSaysSo) {
  ModelSelection selection;
  selection.search_dirs = {dir_ / "empty", dir_ / "does-not-exist"};
  auto served = LoadServedModel(selection, PipelineConfig{});
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  EXPECT_TRUE(served->random_init);
  EXPECT_TRUE(served->model_path.empty());
  EXPECT_NE(served->Describe().find("RANDOM-INIT"), std::string::npos);
  ExpectAligns(*served->pipeline);
  // Its scratch files are gone: the pipeline holds the model in memory.
  for (const auto& entry : fs::directory_iterator(fs::temp_directory_path())) {
    EXPECT_NE(entry.path().filename().string(),
              "sgalign-random-init-" + std::to_string(::getpid()));
  }
}

TEST_F(ServedModelTest, WithoutTheFallbackAMissingShippedModelIsNotFound) {
  ModelSelection selection;
  selection.search_dirs = {dir_ / "empty"};
  selection.random_fallback = false;
  auto served = LoadServedModel(selection, PipelineConfig{});
  EXPECT_EQ(served.status().code(), StatusCode::kNotFound);
  EXPECT_NE(served.status().message().find("random-init"), std::string::npos);
}

TEST_F(ServedModelTest, AnExplicitModelFileWinsOverTheSearchAndMustExist) {
  WriteModel(2, "attributes.txt");
  ModelSelection selection;
  selection.model = (dir_ / "models" / std::string(kShippedModelFile)).string();
  auto served = LoadServedModel(selection, PipelineConfig{});
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  EXPECT_EQ(served->model_path, selection.model);

  selection.model = (dir_ / "empty" / "missing.safetensors").string();
  selection.search_dirs = {dir_ / "models"};  // not used: the explicit file is required
  EXPECT_EQ(LoadServedModel(selection, PipelineConfig{}).status().code(), StatusCode::kNotFound);
}

TEST_F(ServedModelTest, AMissingVocabularyIsAClearErrorAndAWrongOneIsRefused) {
  WriteModel(3, "attributes-v1.txt", /*write_vocab=*/false);
  ModelSelection selection;
  selection.search_dirs = {dir_ / "models"};
  auto missing = LoadServedModel(selection, PipelineConfig{});
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("attributes-v1.txt"), std::string::npos);

  auto two = AttributeVocabulary::FromTerms({{"color", "a"}, {"color", "b"}});
  ASSERT_TRUE(two.ok());
  ASSERT_TRUE(two->Save(dir_ / "two.txt").ok());
  selection.vocab = (dir_ / "two.txt").string();
  EXPECT_EQ(LoadServedModel(selection, PipelineConfig{}).status().code(),
            StatusCode::kFailedPrecondition);
}

TEST_F(ServedModelTest, RandomInitOnRequestTakesTheGivenVocabulary) {
  WriteModel(5, "attributes.txt");
  auto two = AttributeVocabulary::FromTerms({{"color", "a"}, {"color", "b"}});
  ASSERT_TRUE(two.ok());
  ASSERT_TRUE(two->Save(dir_ / "two.txt").ok());
  ModelSelection selection;
  selection.model = std::string(kRandomInitModel);
  selection.vocab = (dir_ / "two.txt").string();
  selection.search_dirs = {dir_ / "models"};  // a shipped model does not override the request
  auto served = LoadServedModel(selection, PipelineConfig{});
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  EXPECT_TRUE(served->random_init);
  EXPECT_EQ(served->vocabulary_path, selection.vocab);
  ExpectAligns(*served->pipeline);
}

}  // namespace
}  // namespace sgalign::service

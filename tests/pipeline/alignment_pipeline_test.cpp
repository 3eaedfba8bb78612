#include "sgalign/pipeline/pipeline.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/testing/synthetic_scenes.h"
#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/feature_cache.h"
#include "sgalign/preprocess/attribute_vocabulary.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

class AlignmentPipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-pipeline-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    auto vocab = AttributeVocabulary::FromTerms(
        {{"color", "white"}, {"color", "brown"}, {"material", "wooden"}});
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    model::RandomInitOptions init;
    init.seed = 5;
    init.vocab_size = vocab->size();
    init.vocabulary = "attributes.txt";
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "model.safetensors", init).ok());

    SyntheticRoomConfig room_config;
    room_config.furniture = 20;
    room_ = new SceneGraph(MakeSyntheticRoom(room_config));
    pair_ = new SyntheticPair(MakeSyntheticPair(*room_, room_config.width, {}));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete room_;
    delete pair_;
  }

  static PipelineConfig Config() {
    PipelineConfig c;
    c.model_path = (*dir_ / "model.safetensors").string();
    c.vocabulary_path = (*dir_ / "attributes.txt").string();
    return c;
  }

  static fs::path* dir_;
  static SceneGraph* room_;
  static SyntheticPair* pair_;
};

fs::path* AlignmentPipelineTest::dir_ = nullptr;
SceneGraph* AlignmentPipelineTest::room_ = nullptr;
SyntheticPair* AlignmentPipelineTest::pair_ = nullptr;

TEST_F(AlignmentPipelineTest, AlignReturnsTopKReferenceCandidatesForEveryKeptSourceObject) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  AlignOptions options;
  options.top_k = 3;
  auto result = (*pipeline)->Align(pair_->source, pair_->reference, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_FALSE(result->matches.empty());
  EXPECT_LE(result->matches.size(), pair_->source.objects.size());
  for (const NodeMatch& m : result->matches) {
    EXPECT_NE(pair_->source.FindObject(m.src_id), nullptr);
    ASSERT_EQ(m.candidates.size(), 3U);
    for (std::size_t c = 0; c < m.candidates.size(); ++c) {
      EXPECT_NE(pair_->reference.FindObject(m.candidates[c].ref_id), nullptr);
      if (c > 0) {
        EXPECT_GE(m.candidates[c - 1].score, m.candidates[c].score);
      }
    }
  }
  EXPECT_GE(result->alignment_score, 0.F);
  EXPECT_EQ(result->overlapping, result->alignment_score > options.overlap_threshold);
}

TEST_F(AlignmentPipelineTest, RepeatedScenesArePreprocessedOnce) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  ASSERT_TRUE((*pipeline)->Align(pair_->source, pair_->reference, {}).ok());
  ASSERT_TRUE((*pipeline)->Align(pair_->source, pair_->reference, {}).ok());
  const PipelineCacheStats stats = (*pipeline)->cache_stats();
  EXPECT_EQ(stats.misses, 2U);
  EXPECT_EQ(stats.hits, 2U);
  EXPECT_EQ(stats.entries, 2U);
}

TEST_F(AlignmentPipelineTest, FingerprintChangesWhenAPointMoves) {
  SceneGraph moved = pair_->source;
  const std::uint64_t before = SceneFingerprint(moved);
  moved.objects[0].points.xyz[0].x() += 0.001F;
  EXPECT_NE(SceneFingerprint(moved), before);
}

TEST_F(AlignmentPipelineTest, FullCloudRegistrationRecoversTheGroundTruthTransform) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  RegisterOptions options;
  options.method = RegistrationMethod::kFullCloud;
  auto result = (*pipeline)->Register(pair_->source, pair_->reference, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_TRUE(result->success) << result->failure_reason;
  EXPECT_LT(RelativeRotationErrorDeg(result->transform, pair_->gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(result->transform, pair_->gt), 5.0);
}

TEST_F(AlignmentPipelineTest, NodeMatchRegistrationReportsTheMatchesItUsed) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  RegisterOptions options;
  options.align.top_k = 1;
  auto result = (*pipeline)->Register(pair_->source, pair_->reference, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_FALSE(result->matches_used.empty());
  if (!result->success) {
    EXPECT_FALSE(result->failure_reason.empty());
  }
}

TEST_F(AlignmentPipelineTest, BadRequestsAreRejectedWithTheRightCode) {
  auto pipeline = CreateAlignmentPipeline(Config());
  ASSERT_TRUE(pipeline.ok());
  AlignOptions zero_k;
  zero_k.top_k = 0;
  EXPECT_EQ((*pipeline)->Align(pair_->source, pair_->reference, zero_k).status().code(),
            StatusCode::kInvalidArgument);
  AlignOptions variant;
  variant.model_variant = "no-such-model";
  EXPECT_EQ((*pipeline)->Align(pair_->source, pair_->reference, variant).status().code(),
            StatusCode::kInvalidArgument);
  AlignOptions modalities;
  modalities.modalities = "P,X";
  EXPECT_EQ((*pipeline)->Align(pair_->source, pair_->reference, modalities).status().code(),
            StatusCode::kInvalidArgument);
  SceneGraph lonely = pair_->source;
  lonely.objects.resize(1);
  lonely.relationships.clear();
  EXPECT_EQ((*pipeline)->Align(lonely, pair_->reference, {}).status().code(),
            StatusCode::kFailedPrecondition);
}

TEST_F(AlignmentPipelineTest, VocabularyThatDoesNotFitTheModelIsRefusedAtCreation) {
  auto other = AttributeVocabulary::FromTerms({{"color", "red"}});
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE(other->Save(*dir_ / "other.txt").ok());
  PipelineConfig config = Config();
  config.vocabulary_path = (*dir_ / "other.txt").string();
  EXPECT_EQ(CreateAlignmentPipeline(config).status().code(), StatusCode::kFailedPrecondition);
  config = Config();
  config.model_path = (*dir_ / "missing.safetensors").string();
  EXPECT_FALSE(CreateAlignmentPipeline(config).ok());
}

}  // namespace
}  // namespace sgalign

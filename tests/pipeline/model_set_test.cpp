// A model set serves several variants behind one pipeline; the pose-invariant variant's
// pipeline matches a scene against a moved copy of itself object for object.
#include "sgalign/pipeline/model_set.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "sgalign/model/random_init.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

class ModelSetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-model-set-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    auto vocab = AttributeVocabulary::FromTerms({{"color", "white"}, {"color", "brown"}});
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    for (const char* variant : {model::kModelVariant, model::kInvariantModelVariant}) {
      model::RandomInitOptions init;
      init.seed = 5;
      init.vocab_size = vocab->size();
      init.num_points = 128;
      init.vocabulary = "attributes.txt";
      init.variant = variant;
      ASSERT_TRUE(
          model::WriteRandomInitModel(*dir_ / (std::string(variant) + ".safetensors"), init).ok());
    }
    SyntheticRoomConfig room_config;
    room_config.furniture = 12;
    room_config.identical_chairs = 0;
    room_ = new SceneGraph(MakeSyntheticRoom(room_config));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete room_;
  }

  static std::unique_ptr<AlignmentPipeline> Pipeline(const char* variant) {
    PipelineConfig c;
    c.model_path = (*dir_ / (std::string(variant) + ".safetensors")).string();
    c.vocabulary_path = (*dir_ / "attributes.txt").string();
    auto p = CreateAlignmentPipeline(c);
    EXPECT_TRUE(p.ok()) << p.status().ToString();
    return p.ok() ? std::move(*p) : nullptr;
  }

  static std::unique_ptr<AlignmentPipeline> BothVariants() {
    std::vector<std::unique_ptr<AlignmentPipeline>> pipelines;
    pipelines.push_back(Pipeline(model::kInvariantModelVariant));
    pipelines.push_back(Pipeline(model::kModelVariant));
    auto set = CreateModelSet(std::move(pipelines), "");
    EXPECT_TRUE(set.ok()) << set.status().ToString();
    return set.ok() ? std::move(*set) : nullptr;
  }

  static SceneGraph MovedRoom() {
    SceneGraph moved = *room_;
    const Eigen::Matrix3f r = Eigen::AngleAxisf(2.1F, Eigen::Vector3f::UnitZ()).toRotationMatrix();
    for (SceneObject& o : moved.objects) {
      for (Eigen::Vector3f& p : o.points.xyz) p = r * p + Eigen::Vector3f(7.5F, -3.0F, 0.4F);
    }
    moved.scan_cloud.reset();
    return moved;
  }

  // Share of source objects whose best candidate is the same object.
  static double TopOneCorrect(const AlignResult& result) {
    int correct = 0;
    for (const NodeMatch& m : result.matches) {
      correct += !m.candidates.empty() && m.candidates.front().ref_id == m.src_id ? 1 : 0;
    }
    return result.matches.empty()
               ? 0.0
               : static_cast<double>(correct) / static_cast<double>(result.matches.size());
  }

  static fs::path* dir_;
  static SceneGraph* room_;
};

fs::path* ModelSetTest::dir_ = nullptr;
SceneGraph* ModelSetTest::room_ = nullptr;

TEST_F(ModelSetTest, TheFirstModelIsTheDefaultAndEachVariantIsSelectable) {
  const auto set = BothVariants();
  ASSERT_NE(set, nullptr);
  EXPECT_EQ(set->model_variant(), model::kInvariantModelVariant);
  EXPECT_EQ(set->model_variants(),
            (std::vector<std::string>{model::kInvariantModelVariant, model::kModelVariant}));

  const SceneGraph moved = MovedRoom();
  const auto inv = Pipeline(model::kInvariantModelVariant);
  const auto paper = Pipeline(model::kModelVariant);
  AlignOptions options;
  const auto by_default = set->Align(*room_, moved, options);
  const auto direct_inv = inv->Align(*room_, moved, options);
  ASSERT_TRUE(by_default.ok() && direct_inv.ok());
  ASSERT_EQ(by_default->matches.size(), direct_inv->matches.size());
  for (std::size_t i = 0; i < by_default->matches.size(); ++i) {
    EXPECT_EQ(by_default->matches[i].candidates.front().ref_id,
              direct_inv->matches[i].candidates.front().ref_id);
  }
  options.model_variant = model::kModelVariant;
  const auto chosen = set->Align(*room_, moved, options);
  const auto direct_paper = paper->Align(*room_, moved, options);
  ASSERT_TRUE(chosen.ok() && direct_paper.ok());
  EXPECT_FLOAT_EQ(chosen->alignment_score, direct_paper->alignment_score);
}

TEST_F(ModelSetTest, TheSimilarityFloorDefaultsPerModelAndAnExplicitOneWins) {
  const auto set = BothVariants();
  ASSERT_NE(set, nullptr);
  const SceneGraph moved = MovedRoom();
  AlignOptions options;
  const auto inv = set->Align(*room_, moved, options);
  ASSERT_TRUE(inv.ok()) << inv.status().ToString();
  EXPECT_FLOAT_EQ(inv->min_similarity, kInvariantDefaultMinSimilarity);
  EXPECT_FLOAT_EQ(inv->min_similarity, 0.6F);  // docs/tune/sgalign-inv.json
  options.model_variant = model::kModelVariant;
  const auto paper = set->Align(*room_, moved, options);
  ASSERT_TRUE(paper.ok()) << paper.status().ToString();
  EXPECT_FLOAT_EQ(paper->min_similarity, kDefaultMinSimilarity);
  EXPECT_FLOAT_EQ(paper->min_similarity, 0.4F);
  // An explicit floor is used as given by either model, and it decides the assignment: above
  // every similarity, nothing is assigned.
  for (const char* variant : {model::kInvariantModelVariant, model::kModelVariant}) {
    options.model_variant = variant;
    options.min_similarity = 0.45F;
    const auto given = set->Align(*room_, moved, options);
    ASSERT_TRUE(given.ok()) << given.status().ToString();
    EXPECT_FLOAT_EQ(given->min_similarity, 0.45F) << variant;
    options.min_similarity = 1.F;
    const auto none = set->Align(*room_, moved, options);
    ASSERT_TRUE(none.ok()) << none.status().ToString();
    EXPECT_TRUE(none->assignment.empty()) << variant;
    options.min_similarity.reset();
  }
}

TEST_F(ModelSetTest, TheInvariantVariantMatchesAMovedCopyObjectForObject) {
  const SceneGraph moved = MovedRoom();
  const auto inv = Pipeline(model::kInvariantModelVariant);
  const auto aligned = inv->Align(*room_, moved, AlignOptions{});
  ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
  // Equal inputs give equal embeddings (even with random weights), so every object's best
  // candidate is itself.
  EXPECT_EQ(TopOneCorrect(*aligned), 1.0);
}

TEST_F(ModelSetTest, AnUnknownVariantIsRefusedWithTheServedOnes) {
  const auto set = BothVariants();
  ASSERT_NE(set, nullptr);
  AlignOptions options;
  options.model_variant = "sgaligner-xl";
  const auto refused = set->Align(*room_, *room_, options);
  ASSERT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("'sgalign-inv', 'sgaligner'"), std::string::npos)
      << refused.status().message();
  RegisterOptions register_options;
  register_options.align.model_variant = "sgaligner-xl";
  EXPECT_EQ(set->Register(*room_, *room_, register_options).status().code(),
            StatusCode::kInvalidArgument);
}

TEST_F(ModelSetTest, CreationRejectsDuplicatesEmptySetsAndAMissingDefault) {
  EXPECT_EQ(CreateModelSet({}, "").status().code(), StatusCode::kInvalidArgument);
  std::vector<std::unique_ptr<AlignmentPipeline>> twice;
  twice.push_back(Pipeline(model::kModelVariant));
  twice.push_back(Pipeline(model::kModelVariant));
  EXPECT_EQ(CreateModelSet(std::move(twice), "").status().code(), StatusCode::kInvalidArgument);
  std::vector<std::unique_ptr<AlignmentPipeline>> one;
  one.push_back(Pipeline(model::kModelVariant));
  EXPECT_EQ(CreateModelSet(std::move(one), model::kInvariantModelVariant).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign

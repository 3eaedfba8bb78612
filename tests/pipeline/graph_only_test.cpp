// Graph-only scenes (no object has points): the graph-only model aligns them on structure,
// relationships and attributes, says which modalities it used, verifies on the object positions
// and registers from them; a point model refuses them naming the model that can; a model set
// routes them to the graph-only model unasked.
#include <filesystem>
#include <memory>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/model_set.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

// The room's objects reduced to what a scene-graph builder reports: centroid and label.
SceneGraph GraphOnly(const SceneGraph& scene) {
  SceneGraph out = scene;
  out.scan_cloud.reset();
  for (SceneObject& o : out.objects) {
    o.centroid = ObjectPosition(o);
    o.points = {};
  }
  return out;
}

class GraphOnlyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-graph-only-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    auto vocab = AttributeVocabulary::FromTerms({{"color", "white"}, {"color", "brown"}});
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    for (const char* variant : {model::kInvariantModelVariant, model::kGraphModelVariant}) {
      model::RandomInitOptions init;
      init.seed = 7;
      init.vocab_size = vocab->size();
      init.num_points = variant == model::kGraphModelVariant ? 1 : 128;
      init.vocabulary = "attributes.txt";
      init.structure_edges = "complete";
      init.variant = variant;
      ASSERT_TRUE(
          model::WriteRandomInitModel(*dir_ / (std::string(variant) + ".safetensors"), init).ok());
    }
    SyntheticRoomConfig room;
    room.furniture = 14;
    room.identical_chairs = 0;
    room_ = new SceneGraph(GraphOnly(MakeSyntheticRoom(room)));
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

  // The room turned about gravity and moved.
  static Eigen::Matrix4f Motion() {
    Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
    t.topLeftCorner<3, 3>() = Eigen::AngleAxisf(1.3F, Eigen::Vector3f::UnitZ()).toRotationMatrix();
    t.topRightCorner<3, 1>() = Eigen::Vector3f(4.F, -2.F, 0.F);
    return t;
  }
  static SceneGraph Moved(const SceneGraph& scene) {
    SceneGraph out = scene;
    const Eigen::Matrix4f t = Motion();
    for (SceneObject& o : out.objects) {
      if (o.centroid)
        *o.centroid = t.topLeftCorner<3, 3>() * *o.centroid + t.topRightCorner<3, 1>();
    }
    return out;
  }

  static fs::path* dir_;
  static SceneGraph* room_;
};

fs::path* GraphOnlyTest::dir_ = nullptr;
SceneGraph* GraphOnlyTest::room_ = nullptr;

TEST_F(GraphOnlyTest, TheGraphModelMatchesAMovedCopyOnStructureRelationshipsAndAttributes) {
  const auto graph = Pipeline(model::kGraphModelVariant);
  ASSERT_NE(graph, nullptr);
  EXPECT_TRUE(room_->IsGraphOnly());
  const SceneGraph moved = Moved(*room_);
  const auto aligned = graph->Align(*room_, moved, AlignOptions{});
  ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
  EXPECT_EQ(aligned->modalities_used, "S,R,A");
  EXPECT_FALSE(aligned->refined);  // no points: no pose search
  ASSERT_TRUE(aligned->verified) << aligned->verification_failure;
  EXPECT_TRUE(aligned->coarse_transform.isApprox(Motion(), 1e-3F)) << aligned->coarse_transform;
  int correct = 0;
  for (const AssignedMatch& a : aligned->assignment) correct += a.src_id == a.ref_id ? 1 : 0;
  EXPECT_GE(correct, static_cast<int>(room_->objects.size()) - 2);

  const auto registered = graph->Register(*room_, moved, RegisterOptions{});
  ASSERT_TRUE(registered.ok()) << registered.status().ToString();
  EXPECT_TRUE(registered->success) << registered->failure_reason;
  EXPECT_EQ(registered->seed, RegistrationSeed::kObjectCentres);
  EXPECT_TRUE(registered->transform.isApprox(Motion(), 1e-3F));
  EXPECT_FALSE(registered->matches_used.empty());
}

TEST_F(GraphOnlyTest, WithoutPositionsOnlyRelationshipsAndAttributesAreUsedAndNothingIsVerified) {
  const auto graph = Pipeline(model::kGraphModelVariant);
  ASSERT_NE(graph, nullptr);
  SceneGraph bare = *room_;
  for (SceneObject& o : bare.objects) o.centroid.reset();
  const auto aligned = graph->Align(bare, bare, AlignOptions{});
  ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
  EXPECT_EQ(aligned->modalities_used, "R,A");
  EXPECT_FALSE(aligned->verification_attempted);
  EXPECT_FALSE(aligned->verified);
  const auto registered = graph->Register(bare, bare, RegisterOptions{});
  ASSERT_TRUE(registered.ok()) << registered.status().ToString();
  EXPECT_FALSE(registered->success);
  EXPECT_NE(registered->failure_reason.find("not every object has a position"), std::string::npos)
      << registered->failure_reason;
  AlignOptions only_s;
  only_s.modalities = "S";
  EXPECT_EQ(graph->Align(bare, bare, only_s).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(GraphOnlyTest, APointModelRefusesAGraphOnlySceneAndAModelSetRoutesItToTheGraphModel) {
  const auto inv = Pipeline(model::kInvariantModelVariant);
  ASSERT_NE(inv, nullptr);
  const auto refused = inv->Align(*room_, *room_, AlignOptions{});
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("sgalign-graph"), std::string::npos)
      << refused.status().message();

  std::vector<std::unique_ptr<AlignmentPipeline>> pipelines;
  pipelines.push_back(Pipeline(model::kInvariantModelVariant));
  pipelines.push_back(Pipeline(model::kGraphModelVariant));
  auto set = CreateModelSet(std::move(pipelines), "");
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  EXPECT_EQ((*set)->model_variant(), model::kInvariantModelVariant);
  const auto routed = (*set)->Align(*room_, Moved(*room_), AlignOptions{});
  ASSERT_TRUE(routed.ok()) << routed.status().ToString();
  EXPECT_EQ(routed->modalities_used, "S,R,A");
  AlignOptions explicit_inv;
  explicit_inv.model_variant = model::kInvariantModelVariant;
  EXPECT_EQ((*set)->Align(*room_, *room_, explicit_inv).status().code(),
            StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace sgalign

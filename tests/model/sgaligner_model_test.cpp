#include "sgalign/model/sgaligner_model.h"

#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sgalign/model/random_init.h"
#include "tests/model/model_test_util.h"

namespace sgalign::model {
namespace {

using ::testing::HasSubstr;

constexpr int kVocab = 9;
constexpr int kPoints = 64;

ModelWeights TestWeights(std::uint64_t seed = 21) {
  RandomInitOptions options;
  options.seed = seed;
  options.vocab_size = kVocab;
  options.num_points = kPoints;
  ModelWeights w = RandomInitWeights(options);
  w.modality_logits << 1.5F, 0.5F, -0.25F, 1.0F;  // distinct weights, to see the blocks
  return w;
}

ModelOptions WithThreads(int threads) {
  ModelOptions options;
  options.threads = threads;
  return options;
}

ModelOptions WithKernels(kernels::InstructionSet isa) {
  ModelOptions options;
  options.instruction_set = isa;
  return options;
}

std::unique_ptr<SgalignerModel> TestModel(const ModelOptions& options = {}) {
  StatusOr<std::unique_ptr<SgalignerModel>> model =
      SgalignerModel::FromWeights(TestWeights(), options);
  EXPECT_TRUE(model.ok()) << model.status().ToString();
  return std::move(model).value();
}

// The model's definition written out layer by layer with the reference layers (layers.h).
SceneEmbeddings Composed(const ModelWeights& w, const SceneFeatures& scene,
                         const Eigen::Vector3f& origin, Modalities enabled) {
  const int n = scene.num_objects();
  SceneEmbeddings e;
  e.modalities = enabled;
  if (enabled.Has(Modality::kObject)) {
    RowMatrixXf pooled(n, 256);
    PointMlpMaxPoolReference(w.point_mlp, scene.points, scene.num_points, origin, pooled);
    e.per_modality[0].resize(n, 100);
    ApplyLinear(w.object_head, pooled, e.per_modality[0]);
  }
  if (enabled.Has(Modality::kStructure)) {
    IncomingEdges graph;
    EXPECT_TRUE(BuildIncomingEdges(n, scene.edges, &graph).ok());
    GatScratch scratch;
    RowMatrixXf h1(n, 256);
    RowMatrixXf h2(n, 256);
    ApplyGat(w.gat1, graph, scene.structure, &scratch, h1);
    ApplyElu(h1);
    ApplyGat(w.gat2, graph, h1, &scratch, h2);
    e.per_modality[1].resize(n, 100);
    ApplyLinear(w.structure_head, h2, e.per_modality[1]);
  }
  if (enabled.Has(Modality::kRelationship)) {
    e.per_modality[2].resize(n, 100);
    ApplyLinear(w.relationship, scene.relationships, e.per_modality[2]);
  }
  if (enabled.Has(Modality::kAttribute)) {
    e.per_modality[3].resize(n, 100);
    ApplyLinear(w.attribute, scene.attributes, e.per_modality[3]);
  }
  std::array<const RowMatrixXf*, 4> blocks{};
  for (const Modality m : kModalityOrder) {
    if (!enabled.Has(m)) continue;
    NormaliseRows(e.per_modality[static_cast<int>(m)]);
    blocks[static_cast<int>(m)] = &e.per_modality[static_cast<int>(m)];
  }
  e.weights = ModalityWeights(w.modality_logits, enabled);
  e.joint.resize(n, 100 * enabled.count());
  ConcatenateJoint(blocks, e.weights, enabled, e.joint);
  return e;
}

float MaxAbsDiff(const RowMatrixXf& a, const RowMatrixXf& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e9F;
  return a.size() == 0 ? 0.0F : (a - b).cwiseAbs().maxCoeff();
}

TEST(SgalignerModelTest, EmbeddingsMatchTheLayerByLayerDefinition) {
  const auto model = TestModel();
  const SceneFeatures scene = testing::RandomScene(1, 9, kPoints, kVocab);
  SceneEmbeddings got;
  ASSERT_TRUE(model->Embed(scene, scene.centre, Modalities::All(), &got).ok());
  const SceneEmbeddings expected = Composed(TestWeights(), scene, scene.centre, Modalities::All());
  EXPECT_LE(MaxAbsDiff(got.joint, expected.joint), 1e-5F);
  for (const Modality m : kModalityOrder) {
    EXPECT_LE(MaxAbsDiff(got.of(m), expected.of(m)), 1e-5F) << ModalityLetter(m);
  }
  EXPECT_EQ(got.joint.cols(), 400);
}

TEST(SgalignerModelTest, ModalityEmbeddingsAreUnitRowsAndJointBlocksCarryTheirWeights) {
  const auto model = TestModel();
  const SceneFeatures scene = testing::RandomScene(2, 6, kPoints, kVocab);
  SceneEmbeddings got;
  ASSERT_TRUE(model->Embed(scene, scene.centre, Modalities::All(), &got).ok());
  const Eigen::Vector4f logits(1.5F, 0.5F, -0.25F, 1.0F);
  const Eigen::Vector4f softmax = logits.array().exp() / logits.array().exp().sum();
  for (const Modality m : kModalityOrder) {
    const int k = static_cast<int>(m);
    EXPECT_NEAR(got.weights[k], softmax[k], 1e-6F);
    for (Eigen::Index r = 0; r < got.of(m).rows(); ++r) {
      EXPECT_NEAR(got.of(m).row(r).norm(), 1.0F, 1e-5F);
    }
    EXPECT_LE(MaxAbsDiff(got.joint.middleCols(100 * k, 100), softmax[k] * got.of(m)), 1e-7F);
  }
}

TEST(SgalignerModelTest, SubsetOfModalitiesGivesItsBlocksWithWeightsOverTheSubset) {
  const auto model = TestModel();
  const SceneFeatures scene = testing::RandomScene(3, 5, kPoints, kVocab);
  const Modalities ps = Modalities::Parse("P+S").value();
  SceneEmbeddings got;
  ASSERT_TRUE(model->Embed(scene, scene.centre, ps, &got).ok());
  EXPECT_EQ(got.joint.cols(), 200);
  EXPECT_EQ(got.of(Modality::kRelationship).size(), 0);
  EXPECT_EQ(got.of(Modality::kAttribute).size(), 0);
  EXPECT_NEAR(got.weights[0] + got.weights[1], 1.0F, 1e-6F);
  EXPECT_NEAR(got.weights[0], 1.0F / (1.0F + std::exp(-1.0F)), 1e-6F);  // logits 1.5 vs 0.5
  const SceneEmbeddings expected = Composed(TestWeights(), scene, scene.centre, ps);
  EXPECT_LE(MaxAbsDiff(got.joint, expected.joint), 1e-5F);
}

TEST(SgalignerModelTest, ObjectEmbeddingDependsOnPointsRelativeToTheOrigin) {
  const auto model = TestModel();
  const Eigen::Vector3f shift(25.0F, -7.0F, 3.0F);
  const SceneFeatures scene = testing::RandomScene(4, 4, kPoints, kVocab);
  SceneFeatures moved = scene;
  moved.points.rowwise() += shift.transpose();
  const Modalities p = Modalities::Of(Modality::kObject);
  SceneEmbeddings a;
  SceneEmbeddings b;
  SceneEmbeddings c;
  ASSERT_TRUE(model->Embed(scene, scene.centre, p, &a).ok());
  ASSERT_TRUE(model->Embed(moved, scene.centre + shift, p, &b).ok());
  ASSERT_TRUE(model->Embed(moved, scene.centre, p, &c).ok());
  EXPECT_LE(MaxAbsDiff(a.joint, b.joint), 1e-4F);  // same relative points
  EXPECT_GT(MaxAbsDiff(a.joint, c.joint), 1e-2F);  // the paper's frame is not pose invariant
}

TEST(SgalignerModelTest, CentroidRootCentresTheStructureRowsOfTheScene) {
  ModelWeights centroid_weights = TestWeights();
  centroid_weights.info.structure_root = kCentroidRoot;
  StatusOr<std::unique_ptr<SgalignerModel>> centroid =
      SgalignerModel::FromWeights(centroid_weights);
  ASSERT_TRUE(centroid.ok()) << centroid.status().ToString();
  const Modalities s = Modalities::Of(Modality::kStructure);
  const SceneFeatures scene = testing::RandomScene(6, 7, kPoints, kVocab);
  SceneFeatures centred = scene;
  centred.structure.rowwise() -= centred.structure.colwise().mean().eval();
  SceneFeatures other_root = scene;  // c_r - c_i for another root r: every row moves alike
  other_root.structure.rowwise() += Eigen::RowVector3f(1.5F, -0.75F, 0.25F);

  SceneEmbeddings got;
  SceneEmbeddings moved_root;
  ASSERT_TRUE((*centroid)->Embed(scene, scene.centre, s, &got).ok());
  ASSERT_TRUE((*centroid)->Embed(other_root, scene.centre, s, &moved_root).ok());
  const SceneEmbeddings expected = Composed(TestWeights(), centred, scene.centre, s);
  EXPECT_LE(MaxAbsDiff(got.joint, expected.joint), 1e-5F);
  EXPECT_LE(MaxAbsDiff(got.joint, moved_root.joint), 1e-5F);

  // The exported root as it is (metadata absent or "most-related") sees the offset.
  SceneEmbeddings as_exported;
  ASSERT_TRUE(TestModel()->Embed(other_root, scene.centre, s, &as_exported).ok());
  EXPECT_GT(MaxAbsDiff(as_exported.joint, moved_root.joint), 1e-3F);
}

TEST(SgalignerModelTest, SeveralThreadsGiveExactlyTheOneThreadResult) {
  const auto one = TestModel();
  const SceneFeatures scene = testing::RandomScene(5, 11, kPoints, kVocab);
  SceneEmbeddings expected;
  ASSERT_TRUE(one->Embed(scene, scene.centre, Modalities::All(), &expected).ok());
  for (const int threads : {2, 3, 16}) {
    const auto model = TestModel(WithThreads(threads));
    SceneEmbeddings got;
    ASSERT_TRUE(model->Embed(scene, scene.centre, Modalities::All(), &got).ok());
    EXPECT_EQ(got.joint, expected.joint) << threads << " threads";
  }
}

TEST(SgalignerModelTest, OneModelServesConcurrentCallersWithTheirOwnWorkspaces) {
  const auto model = TestModel();
  const SceneFeatures a = testing::RandomScene(6, 8, kPoints, kVocab);
  const SceneFeatures b = testing::RandomScene(7, 3, kPoints, kVocab);
  SceneEmbeddings expected_a;
  SceneEmbeddings expected_b;
  ASSERT_TRUE(model->Embed(a, a.centre, Modalities::All(), &expected_a).ok());
  ASSERT_TRUE(model->Embed(b, b.centre, Modalities::All(), &expected_b).ok());
  auto worker = [&](const SceneFeatures& scene, const SceneEmbeddings& expected, bool* same) {
    EmbeddingWorkspace workspace;
    SceneEmbeddings got;
    *same = true;
    for (int i = 0; i < 20; ++i) {
      *same = *same && model->Embed(scene, scene.centre, Modalities::All(), &workspace, &got).ok() &&
              got.joint == expected.joint;
    }
  };
  bool same_a = false;
  bool same_b = false;
  std::thread ta(worker, std::cref(a), std::cref(expected_a), &same_a);
  std::thread tb(worker, std::cref(b), std::cref(expected_b), &same_b);
  ta.join();
  tb.join();
  EXPECT_TRUE(same_a);
  EXPECT_TRUE(same_b);
}

TEST(SgalignerModelTest, WorkspaceGrowsToTheLargestSceneAndIsReused) {
  const auto model = TestModel();
  const SceneFeatures big = testing::RandomScene(8, 12, kPoints, kVocab);
  const SceneFeatures small = testing::RandomScene(9, 3, kPoints, kVocab);
  EmbeddingWorkspace workspace;
  SceneEmbeddings first;
  ASSERT_TRUE(model->Embed(big, big.centre, Modalities::All(), &workspace, &first).ok());
  const std::size_t capacity = workspace.capacity_floats();
  EXPECT_GT(capacity, 0U);
  SceneEmbeddings small_out;
  ASSERT_TRUE(model->Embed(small, small.centre, Modalities::All(), &workspace, &small_out).ok());
  SceneEmbeddings fresh_small;
  ASSERT_TRUE(model->Embed(small, small.centre, Modalities::All(), &fresh_small).ok());
  EXPECT_EQ(small_out.joint, fresh_small.joint);
  SceneEmbeddings again;
  ASSERT_TRUE(model->Embed(big, big.centre, Modalities::All(), &workspace, &again).ok());
  EXPECT_EQ(again.joint, first.joint);
  EXPECT_EQ(workspace.capacity_floats(), capacity);
}

TEST(SgalignerModelTest, EveryKernelVariantGivesTheSameEmbeddings) {
  const SceneFeatures scene = testing::RandomScene(10, 6, kPoints, kVocab);
  const auto baseline = TestModel(WithKernels(kernels::InstructionSet::kBaseline));
  SceneEmbeddings expected;
  ASSERT_TRUE(baseline->Embed(scene, scene.centre, Modalities::All(), &expected).ok());
  for (const auto isa : {kernels::InstructionSet::kAvx2, kernels::InstructionSet::kAvx512}) {
    if (!kernels::CpuSupports(isa)) continue;
    const auto model = TestModel(WithKernels(isa));
    EXPECT_EQ(model->instruction_set(), isa);
    SceneEmbeddings got;
    ASSERT_TRUE(model->Embed(scene, scene.centre, Modalities::All(), &got).ok());
    EXPECT_LE(MaxAbsDiff(got.joint, expected.joint), 1e-5F) << kernels::InstructionSetName(isa);
  }
}

TEST(SgalignerModelTest, LoadsARandomInitModelFile) {
  testing::TempDir dir;
  RandomInitOptions options;
  options.seed = 21;
  options.vocab_size = kVocab;
  options.num_points = kPoints;
  ASSERT_TRUE(WriteRandomInitModel(dir.path() / "m.safetensors", options).ok());
  StatusOr<std::unique_ptr<SgalignerModel>> model =
      SgalignerModel::Load(dir.path() / "m.safetensors");
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  EXPECT_EQ((*model)->info().vocab_size, kVocab);
  EXPECT_EQ((*model)->info().num_points, kPoints);
  EXPECT_EQ((*model)->instruction_set(), kernels::BestInstructionSet());
  const SceneFeatures scene = testing::RandomScene(12, 4, kPoints, kVocab);
  SceneEmbeddings got;
  ASSERT_TRUE((*model)->Embed(scene, scene.centre, Modalities::All(), &got).ok());
  EXPECT_EQ(got.joint.rows(), 4);
}

TEST(SgalignerModelTest, SceneWithoutObjectsGivesEmptyEmbeddings) {
  const auto model = TestModel();
  SceneFeatures scene = testing::RandomScene(13, 0, kPoints, kVocab);
  scene.centre.setZero();  // the mean of no points is undefined
  SceneEmbeddings got;
  ASSERT_TRUE(model->Embed(scene, scene.centre, Modalities::All(), &got).ok());
  EXPECT_EQ(got.joint.rows(), 0);
  EXPECT_EQ(got.joint.cols(), 400);
}

TEST(SgalignerModelTest, InvalidOptionsAreRefused) {
  EXPECT_EQ(SgalignerModel::FromWeights(TestWeights(), WithThreads(0)).status().code(),
            StatusCode::kInvalidArgument);
}

// A scene the model cannot embed: the error names the problem and *out is left as it was.
void ExpectRefused(const SceneFeatures& scene, Modalities enabled, StatusCode code,
                   const std::string& message) {
  const auto model = TestModel();
  SceneEmbeddings out;
  out.joint = RowMatrixXf::Constant(1, 1, 42.0F);
  const Status s = model->Embed(scene, scene.centre, enabled, &out);
  ASSERT_FALSE(s.ok()) << message;
  EXPECT_EQ(s.code(), code) << s.ToString();
  EXPECT_THAT(s.message(), HasSubstr(message));
  EXPECT_THAT(s.message(), HasSubstr("scene '" + scene.scene_id + "'"));
  EXPECT_EQ(out.joint, RowMatrixXf::Constant(1, 1, 42.0F));
}

TEST(SgalignerModelTest, MismatchedInputsAreRefusedWithoutTouchingTheOutput) {
  const SceneFeatures good = testing::RandomScene(14, 4, kPoints, kVocab);
  SceneFeatures s = good;
  s.attributes = RowMatrixXf::Zero(4, kVocab + 1);
  ExpectRefused(s, Modalities::All(), StatusCode::kInvalidArgument, "attributes is 4 x 10");
  s = good;
  s.edges.push_back({1, 4});
  ExpectRefused(s, Modalities::All(), StatusCode::kInvalidArgument, "refers to a row outside");
  s = good;
  s.points(kPoints * 2 + 5, 1) = std::numeric_limits<float>::infinity();
  ExpectRefused(s, Modalities::All(), StatusCode::kInvalidArgument,
                "object row 2 has a non-finite point");
  s = good;
  s.relationships = RowMatrixXf::Zero(4, 40);
  ExpectRefused(s, Modalities::All(), StatusCode::kInvalidArgument, "relationships is 4 x 40");
  s = testing::RandomScene(15, 4, kPoints / 2, kVocab);
  ExpectRefused(s, Modalities::All(), StatusCode::kInvalidArgument,
                "objects have 32 points, the model was trained with 64");
  s = good;
  s.points.conservativeResize(s.points.rows() - 1, 3);
  ExpectRefused(s, Modalities::All(), StatusCode::kInvalidArgument, "points has 255 rows");
  ExpectRefused(good, Modalities(), StatusCode::kInvalidArgument, "no modality");
}

TEST(SgalignerModelTest, InputsOfDisabledModalitiesAreNotRequired) {
  const auto model = TestModel();
  SceneFeatures scene = testing::RandomScene(16, 4, kPoints, kVocab);
  scene.attributes.resize(0, 0);
  scene.structure.resize(0, 3);
  SceneEmbeddings got;
  EXPECT_TRUE(model->Embed(scene, scene.centre, Modalities::Parse("P,R").value(), &got).ok());
}

TEST(SgalignerModelTest, ModalityTheModelWasNotTrainedWithIsAFailedPrecondition) {
  ModelWeights w = TestWeights();
  w.info.trained = Modalities::Parse("P,S,R").value();
  const auto model = SgalignerModel::FromWeights(std::move(w)).value();
  const SceneFeatures scene = testing::RandomScene(17, 3, kPoints, kVocab);
  SceneEmbeddings out;
  const Status s = model->Embed(scene, scene.centre, Modalities::All(), &out);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("trained with P,S,R only"));
  EXPECT_TRUE(model->Embed(scene, scene.centre, Modalities::Parse("P,S,R").value(), &out).ok());
}

}  // namespace
}  // namespace sgalign::model

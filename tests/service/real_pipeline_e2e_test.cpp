// End to end with the real AlignmentPipeline (pre-processing, a randomly initialised SGAligner
// model, node matching, registration): the service's plumbing around the method itself. The
// model is untrained, so the tests assert on the shape of the answers, not on their accuracy.
#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>
#include <unistd.h>

#include "client/lib/alignment_client.h"
#include "service/server/alignment_server.h"
#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/model_set.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign::service {
namespace {

namespace fs = std::filesystem;
using client::SceneByRef;

class RealPipelineE2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-service-real-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    auto vocab = AttributeVocabulary::FromTerms(
        {{"color", "white"}, {"color", "brown"}, {"material", "wooden"}});
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    model::RandomInitOptions init;
    init.seed = 11;
    init.vocab_size = vocab->size();
    init.vocabulary = "attributes.txt";
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "model.safetensors", init).ok());
    init.variant = model::kGraphModelVariant;
    init.num_points = 1;
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "graph.safetensors", init).ok());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  static std::unique_ptr<AlignmentPipeline> Load(const char* file) {
    PipelineConfig config;
    config.model_path = (*dir_ / file).string();
    config.vocabulary_path = (*dir_ / "attributes.txt").string();
    auto pipeline = CreateAlignmentPipeline(config);
    EXPECT_TRUE(pipeline.ok()) << pipeline.status().ToString();
    return pipeline.ok() ? std::move(pipeline).value() : nullptr;
  }

  // The point model, and the graph-only one beside it (a model set, as the server loads the
  // shipped models).
  void SetUp() override {
    std::vector<std::unique_ptr<AlignmentPipeline>> both;
    both.push_back(Load("model.safetensors"));
    both.push_back(Load("graph.safetensors"));
    auto set = CreateModelSet(std::move(both), "");
    ASSERT_TRUE(set.ok()) << set.status().ToString();
    pipeline_ = std::move(set).value();
    backend_ = std::make_unique<ServiceBackend>(NewEmbeddedBackend());
    AlignmentServerOptions options;
    options.grpc = {"127.0.0.1", 0};
    options.rest.reset();
    options.worker_slots = 2;
    options.worker.dequeue_wait = std::chrono::milliseconds(20);
    server_ = std::make_unique<AlignmentServer>(*backend_, pipeline_.get(), std::move(options));
    ASSERT_TRUE(server_->Start().ok());
    client::ClientOptions client_options;
    client_options.server = "127.0.0.1:" + std::to_string(server_->grpc_port());
    client_options.call_timeout = std::chrono::seconds(300);
    client_ = std::move(client::AlignmentClient::Connect(client_options)).value();
  }

  void TearDown() override {
    if (server_) server_->Shutdown(std::chrono::milliseconds(100));
  }

  static SyntheticPair Pair(std::uint64_t seed) {
    SyntheticRoomConfig room;
    room.furniture = 10;
    room.density = 150.F;
    room.seed = seed;
    SyntheticPairConfig pair;
    pair.seed = seed + 100;
    return MakeSyntheticPair(MakeSyntheticRoom(room), room.width, pair);
  }

  std::string Upload(const SceneGraph& scene) {
    auto up = client_->UploadScene(scene);
    EXPECT_TRUE(up.ok()) << up.status().ToString();
    return up.ok() ? up->scene_ref() : "";
  }

  v1::Job Await(const std::string& id) {
    for (;;) {
      auto job = client_->WaitJob(id, std::chrono::seconds(60));
      EXPECT_TRUE(job.ok()) << job.status().ToString();
      if (!job.ok() || job->state() >= v1::JOB_STATE_SUCCEEDED) return job.ok() ? *job : v1::Job{};
    }
  }

  static fs::path* dir_;
  std::unique_ptr<AlignmentPipeline> pipeline_;
  std::unique_ptr<ServiceBackend> backend_;
  std::unique_ptr<AlignmentServer> server_;
  std::unique_ptr<client::AlignmentClient> client_;
};

fs::path* RealPipelineE2eTest::dir_ = nullptr;

TEST_F(RealPipelineE2eTest, AlignAndRegisterAPairThroughTheService) {
  const SyntheticPair pair = Pair(3);
  const std::string src = Upload(pair.source);
  const std::string ref = Upload(pair.reference);
  v1::AlignOptions top3;
  top3.set_top_k(3);
  auto aligned = client_->Submit(client::AlignSpec(SceneByRef(src), SceneByRef(ref), top3));
  ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
  const v1::Job align = Await(aligned->job_id());
  ASSERT_EQ(align.state(), v1::JOB_STATE_SUCCEEDED) << align.error().message();
  ASSERT_GT(align.result().align().matches_size(), 0);
  for (const v1::NodeMatch& m : align.result().align().matches()) {
    EXPECT_NE(pair.source.FindObject(m.src_id()), nullptr);
    ASSERT_EQ(m.candidates_size(), 3);
    for (const v1::MatchCandidate& c : m.candidates()) {
      EXPECT_NE(pair.reference.FindObject(c.ref_id()), nullptr);
    }
  }

  auto registered = client_->Submit(client::RegisterSpec(SceneByRef(src), SceneByRef(ref)));
  ASSERT_TRUE(registered.ok());
  const v1::Job reg = Await(registered->job_id());
  ASSERT_EQ(reg.state(), v1::JOB_STATE_SUCCEEDED) << reg.error().message();
  EXPECT_EQ(reg.result().registration().transform().m_size(), 16);
  if (!reg.result().registration().success()) {
    EXPECT_FALSE(reg.result().registration().failure_reason().empty());
  }
}

// Scenes uploaded as graphs only (labels, attributes, relationships and centroids, no points) go
// to the graph-only model unasked; the answers say which modalities were used and where the
// transform came from.
TEST_F(RealPipelineE2eTest, GraphOnlyScenesAreAlignedAndRegisteredOnTheirObjectCentres) {
  SyntheticPair pair = Pair(4);
  for (SceneGraph* g : {&pair.source, &pair.reference}) {
    g->scan_cloud.reset();
    for (SceneObject& o : g->objects) {
      o.centroid = ObjectPosition(o);
      o.points = {};
    }
  }
  const std::string src = Upload(pair.source);
  const std::string ref = Upload(pair.reference);
  auto aligned = client_->Submit(client::AlignSpec(SceneByRef(src), SceneByRef(ref), {}));
  ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
  const v1::Job align = Await(aligned->job_id());
  ASSERT_EQ(align.state(), v1::JOB_STATE_SUCCEEDED) << align.error().message();
  EXPECT_EQ(align.result().align().modalities_used(), "S,R,A");
  EXPECT_EQ(align.result().align().matches_size(),
            static_cast<int>(pair.source.objects.size()));  // no object is too small to keep

  auto registered = client_->Submit(client::RegisterSpec(SceneByRef(src), SceneByRef(ref)));
  ASSERT_TRUE(registered.ok());
  const v1::Job reg = Await(registered->job_id());
  ASSERT_EQ(reg.state(), v1::JOB_STATE_SUCCEEDED) << reg.error().message();
  EXPECT_EQ(reg.result().registration().seed(), "object_centres");
  if (!reg.result().registration().success()) {
    EXPECT_NE(reg.result().registration().failure_reason().find("graph-only"), std::string::npos);
  }
}

TEST_F(RealPipelineE2eTest, MosaicOfFourSubScenesGivesAPosePerScene) {
  const SyntheticPair a = Pair(5);
  const SyntheticPair b = Pair(6);
  std::vector<v1::SceneInput> scenes;
  for (const SceneGraph* s : {&a.source, &a.reference, &b.source, &b.reference}) {
    scenes.push_back(SceneByRef(Upload(*s)));
  }
  v1::MosaicOptions options;
  options.set_origin_index(1);
  options.set_method(v1::MOSAIC_METHOD_TO_ORIGIN);
  auto job = client_->Submit(client::MosaicSpec(scenes, options));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  const v1::Job done = Await(job->job_id());
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error().message();
  EXPECT_EQ(done.progress().done(), 3);
  const v1::MosaicResult& m = done.result().mosaic();
  ASSERT_EQ(m.poses_size(), 4);
  EXPECT_LE(m.edges_size(), 3);  // the edges the pipeline used
  for (const v1::MosaicEdge& e : m.edges()) EXPECT_EQ(e.ref_index(), 1);
  ASSERT_TRUE(m.poses(1).placed());  // the origin is the common frame
  EXPECT_FLOAT_EQ(m.poses(1).pose().m(0), 1.F);
  EXPECT_FLOAT_EQ(m.poses(1).pose().m(3), 0.F);
  EXPECT_EQ(m.poses_size() - m.unplaced_size(),
            static_cast<int>(std::count_if(m.poses().begin(), m.poses().end(),
                                           [](const v1::ScenePose& p) { return p.placed(); })));
}

// The global mosaic (the default) with the real pipeline: the screening embeds each scene once
// and keeps each scene's best partners, every candidate is registered, the pose graph combines
// them. The model is untrained: the test checks the shape of the answer.
TEST_F(RealPipelineE2eTest, GlobalMosaicScreensRegistersAndCombines) {
  const SyntheticPair a = Pair(5);
  const SyntheticPair b = Pair(6);
  std::vector<v1::SceneInput> scenes;
  for (const SceneGraph* s : {&a.source, &a.reference, &b.source, &b.reference}) {
    scenes.push_back(SceneByRef(Upload(*s)));
  }
  v1::MosaicOptions options;
  options.mutable_screening()->set_top_k(1);
  options.mutable_screening()->set_min_score(2.F);  // the top-1 partners only
  auto job = client_->Submit(client::MosaicSpec(scenes, options));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  const v1::Job done = Await(job->job_id());
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error().message();
  const v1::MosaicResult& m = done.result().mosaic();
  EXPECT_EQ(m.method(), v1::MOSAIC_METHOD_GLOBAL);
  EXPECT_EQ(m.screened_pairs(), 6);
  // Each scene's best partner: at least 2 distinct pairs (mutual bests), at most 4.
  EXPECT_GE(m.candidate_pairs(), 2);
  EXPECT_LE(m.candidate_pairs(), 4);
  EXPECT_EQ(done.progress().done(), m.candidate_pairs());
  ASSERT_EQ(m.poses_size(), 4);
  ASSERT_TRUE(m.poses(0).placed());
  EXPECT_EQ(m.poses(0).component(), 0);
  EXPECT_EQ(m.edges_size() + m.rejected_edges_size() + m.failed_pairs(), m.candidate_pairs());
  for (const v1::ScenePose& p : m.poses()) EXPECT_EQ(p.placed(), p.component() == 0);
}

}  // namespace
}  // namespace sgalign::service

// Localize jobs end to end: a real server (AlignmentServer over the embedded backend, or over
// Redis as tests/service/redis runs this suite; gRPC and REST on loopback) with the real pipeline
// and a randomly initialised model. Every object of the constructed room gets an attribute word of
// its own, so the attribute modality alone identifies it and the answers can be checked against the
// known poses: a cut of the room localised in the whole room (SubmitJob, the synchronous Localize
// RPC, POST /v1/localize), in the map of a mosaic job of two overlapping cuts, and the bad
// requests.
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <google/protobuf/util/json_util.h>

#include "client/lib/alignment_client.h"
#include "service/server/alignment_server.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "tests/service/server_fixture.h"
#include "tests/support/synthetic_scenes.h"

// After Eigen: glibc's <resolv.h>, which httplib includes, defines the macro _res.
#include <httplib.h>

namespace sgalign::service {
namespace {

namespace fs = std::filesystem;
using client::SceneByRef;

constexpr int kWords = 64;

Eigen::Matrix4f MatrixOf(const v1::Transform& t) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  if (t.m_size() != 16) return m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = t.m(4 * r + c);
  }
  return m;
}

class LocalizeE2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sgalign-localize-e2e-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    std::vector<AttributeTerm> terms;
    for (int w = 0; w < kWords; ++w) terms.push_back({"color", "c" + std::to_string(w)});
    auto vocab = AttributeVocabulary::FromTerms(terms);
    ASSERT_TRUE(vocab.ok());
    ASSERT_TRUE(vocab->Save(*dir_ / "attributes.txt").ok());
    model::RandomInitOptions init;
    init.seed = 9;
    init.vocab_size = vocab->size();
    init.vocabulary = "attributes.txt";
    ASSERT_TRUE(model::WriteRandomInitModel(*dir_ / "model.safetensors", init).ok());
    SyntheticRoomConfig room;
    room.furniture = 24;
    width_ = room.width;
    room_ = new SceneGraph(MakeSyntheticRoom(room));
    room.sampling_seed = 77;
    resampled_ = new SceneGraph(MakeSyntheticRoom(room));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete room_;
    delete resampled_;
  }

  void SetUp() override {
    PipelineConfig config;
    config.model_path = (*dir_ / "model.safetensors").string();
    config.vocabulary_path = (*dir_ / "attributes.txt").string();
    auto pipeline = CreateAlignmentPipeline(config);
    ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
    pipeline_ = std::move(pipeline).value();
    // Embedded, or Redis where tests/service/redis runs this suite (redis_server_e2e_backend.cpp).
    backend_ = std::make_unique<ServiceBackend>(testing::MakeServerBackend({}));
    AlignmentServerOptions options;
    options.grpc = {"127.0.0.1", 0};
    options.rest = ListenAddress{"127.0.0.1", 0};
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

  // A cut [0, max_x) of one capture against the cut [min_x, 1) of the other, each moved; every
  // object named by its own attribute word.
  static SyntheticPair Cut(float max_x, float min_x, std::uint64_t seed) {
    SyntheticPairConfig config;
    config.source_max_x = max_x;
    config.reference_min_x = min_x;
    config.seed = seed;
    SyntheticPair pair = MakeSyntheticPair(*resampled_, *room_, width_, config);
    for (SceneGraph* g : {&pair.source, &pair.reference}) {
      for (SceneObject& o : g->objects)
        o.attributes["color"] = {"c" + std::to_string(o.id % kWords)};
    }
    return pair;
  }

  static v1::LocalizeOptions Options() {
    v1::LocalizeOptions o;
    o.mutable_registration()->mutable_align()->set_modalities("A");
    return o;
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

  static double Sample(const std::string& metrics, const std::string& series) {
    const std::size_t at = metrics.find("\n" + series + " ");
    if (at == std::string::npos) return 0;
    return std::stod(metrics.substr(at + series.size() + 2));
  }

  static fs::path* dir_;
  static float width_;
  static SceneGraph* room_;
  static SceneGraph* resampled_;
  std::unique_ptr<AlignmentPipeline> pipeline_;
  std::unique_ptr<ServiceBackend> backend_;
  std::unique_ptr<AlignmentServer> server_;
  std::unique_ptr<client::AlignmentClient> client_;
};

fs::path* LocalizeE2eTest::dir_ = nullptr;
float LocalizeE2eTest::width_ = 0.F;
SceneGraph* LocalizeE2eTest::room_ = nullptr;
SceneGraph* LocalizeE2eTest::resampled_ = nullptr;

TEST_F(LocalizeE2eTest, AScanIsLocalisedInTheWholeRoomThroughJobsTheSyncCallAndRest) {
  const SyntheticPair pair = Cut(0.4F, 0.F, 4);  // the reference is the whole room
  const std::string scan = Upload(pair.source);
  const std::string map = Upload(pair.reference);
  httplib::Client http("127.0.0.1", server_->rest_port());
  http.set_read_timeout(300, 0);  // a localisation takes seconds, and much longer sanitized
  const std::string before = http.Get("/metrics")->body;

  v1::LocalizeOptions options = Options();
  options.set_top_k(3);
  auto submitted =
      client_->Submit(client::LocalizeInScene(SceneByRef(scan), SceneByRef(map), options));
  ASSERT_TRUE(submitted.ok()) << submitted.status().ToString();
  EXPECT_EQ(submitted->kind(), v1::JOB_KIND_LOCALIZE);
  const v1::Job job = Await(submitted->job_id());
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
  ASSERT_TRUE(job.result().has_localize());
  const v1::LocalizeResult& r = job.result().localize();
  ASSERT_TRUE(r.localized()) << r.registration().failure_reason();
  EXPECT_LT(RelativeRotationErrorDeg(MatrixOf(r.pose()), pair.gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(MatrixOf(r.pose()), pair.gt), 5.0);
  EXPECT_EQ(r.map_scene_ref(), map);
  EXPECT_EQ(r.map_objects(), static_cast<int>(pair.reference.objects.size()));
  EXPECT_GT(r.scan_coverage(), 0.7F);
  EXPECT_GT(r.map_fitness(), 0.8F);
  EXPECT_EQ(r.map_objects_sources_size(), 0);  // a scene map keeps its own ids
  int correct = 0;
  for (const v1::NodeMatch& m : r.alignment().matches()) {
    ASSERT_EQ(m.candidates_size(), 3);
    correct += m.candidates(0).ref_id() == m.src_id() ? 1 : 0;
  }
  EXPECT_GE(correct, r.scan_objects() * 8 / 10);
  EXPECT_EQ(job.scene_refs_size(), 2);

  // The synchronous call, through the same queue.
  v1::LocalizeJob sync;
  *sync.mutable_scan() = SceneByRef(scan);
  *sync.mutable_map()->mutable_scene() = SceneByRef(map);
  *sync.mutable_options() = Options();
  auto direct = client_->Localize(sync, std::chrono::seconds(120));
  ASSERT_TRUE(direct.ok()) << direct.status().ToString();
  EXPECT_TRUE(direct->localized());
  EXPECT_LT(RelativeTranslationErrorCm(MatrixOf(direct->pose()), pair.gt), 5.0);

  // REST: POST /v1/localize with the proto JSON mapping.
  std::string body;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(sync, &body).ok());
  auto rest = http.Post("/v1/localize", body, "application/json");
  ASSERT_TRUE(rest);
  ASSERT_EQ(rest->status, 200) << rest->body;
  const nlohmann::json answer = nlohmann::json::parse(rest->body);
  EXPECT_TRUE(answer.value("localized", false));
  EXPECT_EQ(answer["pose"]["m"].size(), 16U);

  // Metrics: the kind label and the localisation outcomes.
  std::string after = http.Get("/metrics")->body;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (Sample(after, "sgalign_queue_depth") != 0 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    after = http.Get("/metrics")->body;
  }
  const auto grew = [&](const std::string& series) {
    return Sample(after, series) - Sample(before, series);
  };
  EXPECT_EQ(grew("sgalign_jobs_submitted_total{kind=\"localize\"}"), 3);
  EXPECT_EQ(grew("sgalign_jobs_completed_total{kind=\"localize\",outcome=\"succeeded\"}"), 3);
  EXPECT_EQ(grew("sgalign_localizations_total{map=\"scene\",outcome=\"registered\"}") +
                grew("sgalign_localizations_total{map=\"scene\",outcome=\"map_refined\"}"),
            3);
}

TEST_F(LocalizeE2eTest, AScanIsLocalisedInTheFusedMapOfAMosaicJob) {
  // Two overlapping cuts of the room as a mosaic job (origin: scene 1, the cut [0.35, 1)).
  const SyntheticPair halves = Cut(0.6F, 0.35F, 5);
  const std::string a = Upload(halves.source);
  const std::string b = Upload(halves.reference);
  v1::MosaicOptions mosaic_options;
  mosaic_options.set_origin_index(1);
  mosaic_options.mutable_registration()->mutable_align()->set_modalities("A");
  auto mosaic = client_->Submit(client::MosaicSpec({SceneByRef(a), SceneByRef(b)}, mosaic_options));
  ASSERT_TRUE(mosaic.ok()) << mosaic.status().ToString();
  const v1::Job mosaic_done = Await(mosaic->job_id());
  ASSERT_EQ(mosaic_done.state(), v1::JOB_STATE_SUCCEEDED) << mosaic_done.error().message();
  ASSERT_EQ(mosaic_done.result().mosaic().unplaced_size(), 0);

  // The scan: a cut of A's capture, in A's moved frame; its truth in the origin's (B's) frame is
  // that of the halves, gt.
  const SyntheticPair scan_pair = Cut(0.5F, 0.35F, 5);
  const std::string scan = Upload(scan_pair.source);
  auto submitted =
      client_->Submit(client::LocalizeInMosaic(SceneByRef(scan), mosaic->job_id(), Options()));
  ASSERT_TRUE(submitted.ok()) << submitted.status().ToString();
  const v1::Job job = Await(submitted->job_id());
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
  const v1::LocalizeResult& r = job.result().localize();
  ASSERT_TRUE(r.localized()) << r.registration().failure_reason();
  EXPECT_LT(RelativeRotationErrorDeg(MatrixOf(r.pose()), scan_pair.gt), 2.0);
  EXPECT_LT(RelativeTranslationErrorCm(MatrixOf(r.pose()), scan_pair.gt), 5.0);
  EXPECT_EQ(r.mosaic_job_id(), mosaic->job_id());
  // The map fuses the objects both cuts see: fewer map objects than the two scenes hold.
  EXPECT_GT(r.fused_objects(), 0);
  EXPECT_LT(r.map_objects(),
            static_cast<int>(halves.source.objects.size() + halves.reference.objects.size()));
  ASSERT_EQ(r.map_objects_sources_size(), r.map_objects());
  // Every assigned match names a map object that stands for the same object of the room.
  std::map<int, const v1::MapObject*> by_id;
  for (const v1::MapObject& m : r.map_objects_sources()) by_id[m.map_id()] = &m;
  int correct = 0;
  for (const v1::AssignedMatch& m : r.alignment().assignment()) {
    ASSERT_TRUE(by_id.contains(m.ref_id()));
    const v1::MapObjectSource& s = by_id[m.ref_id()]->sources(0);
    EXPECT_EQ(s.scene_ref(), s.scene_index() == 0 ? a : b);
    correct += s.object_id() == m.src_id() ? 1 : 0;
  }
  EXPECT_GE(correct, r.alignment().assignment_size() * 8 / 10);
  EXPECT_GT(correct, 5);
}

TEST_F(LocalizeE2eTest, BadLocalizeRequestsGetClearErrorsAndStoreNothing) {
  const SyntheticPair pair = Cut(0.4F, 0.F, 4);
  const std::string scan = Upload(pair.source);
  const std::string map = Upload(pair.reference);
  const auto expect = [&](const v1::JobSpec& spec, StatusCode code, const std::string& words) {
    auto job = client_->Submit(spec);
    ASSERT_FALSE(job.ok());
    EXPECT_EQ(job.status().code(), code) << job.status().ToString();
    EXPECT_NE(job.status().message().find(words), std::string::npos) << job.status().message();
  };
  v1::JobSpec no_map;
  *no_map.mutable_localize()->mutable_scan() = SceneByRef(scan);
  expect(no_map, StatusCode::kInvalidArgument, "spec.localize.map");
  expect(client::LocalizeInMosaic(SceneByRef(scan), "job-none"), StatusCode::kNotFound, "job");
  expect(client::LocalizeInMosaic(SceneByRef(scan), "not a job id!"), StatusCode::kInvalidArgument,
         "mosaic_job_id");
  v1::LocalizeOptions top_k;
  top_k.set_top_k(0);
  expect(client::LocalizeInScene(SceneByRef(scan), SceneByRef(map), top_k),
         StatusCode::kInvalidArgument, "top_k");
  v1::LocalizeOptions fuse;
  fuse.set_fuse_distance(-1.F);
  expect(client::LocalizeInScene(SceneByRef(scan), SceneByRef(map), fuse),
         StatusCode::kInvalidArgument, "fuse_distance");
  v1::LocalizeOptions inlier;
  inlier.mutable_registration()->set_inlier_threshold(-1.F);
  expect(client::LocalizeInScene(SceneByRef(scan), SceneByRef(map), inlier),
         StatusCode::kInvalidArgument, "inlier_threshold");
  expect(client::LocalizeInScene(SceneByRef(scan), SceneByRef("sha256:" + std::string(64, 'a'))),
         StatusCode::kNotFound, "spec.localize.map.scene");
  // A job that is not a mosaic is no map.
  auto align = client_->Submit(client::AlignSpec(SceneByRef(scan), SceneByRef(map)));
  ASSERT_TRUE(align.ok());
  expect(client::LocalizeInMosaic(SceneByRef(scan), align->job_id()), StatusCode::kInvalidArgument,
         "not a mosaic");
  auto listed = client_->ListJobs({});
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(listed->jobs_size(), 1);  // only the align job was accepted
}

}  // namespace
}  // namespace sgalign::service

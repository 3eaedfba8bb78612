// End to end: the whole server in-process on free loopback ports (embedded queue, in-process
// workers, the label-matching test pipeline), driven over gRPC with the client library and over
// REST with an HTTP client.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <thread>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "service/api/scene_codec.h"
#include "sgalign/v1/sgalign.grpc.pb.h"
#include "tests/service/server_fixture.h"
#include "tests/service/test_scenes.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::service {
namespace {

using client::AlignSpec;
using client::MosaicSpec;
using client::RegisterSpec;
using client::SceneByRef;
using client::SceneInline;
using std::chrono::milliseconds;
using testing::MakeScene;

std::string Json(const google::protobuf::Message& m) {
  std::string out;
  EXPECT_TRUE(google::protobuf::util::MessageToJsonString(m, &out).ok());
  return out;
}

template <typename Message>
Message FromJson(const std::string& json) {
  Message m;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &m).ok()) << json;
  return m;
}

// The value of the first sample line of `metrics` that starts with `series` (0 if none).
double Sample(const std::string& metrics, const std::string& series) {
  std::size_t at = 0;
  while ((at = metrics.find(series, at)) != std::string::npos) {
    if (at == 0 || metrics[at - 1] == '\n') {
      const std::size_t space = metrics.find(' ', at + series.size());
      return std::stod(metrics.substr(space + 1, metrics.find('\n', space) - space - 1));
    }
    at += series.size();
  }
  return 0;
}

class ServerE2eTest : public testing::ServerFixture {
 protected:
  v1::Job AwaitTerminal(client::AlignmentClient& c, const std::string& id) {
    for (;;) {
      auto job = c.WaitJob(id, std::chrono::seconds(30));
      EXPECT_TRUE(job.ok()) << job.status().ToString();
      if (!job.ok() || job->state() >= v1::JOB_STATE_SUCCEEDED) return job.ok() ? *job : v1::Job{};
    }
  }
  void ExpectHealthyAndServing() {
    EXPECT_EQ(testing::HealthStatus(GrpcAddress(), "sgalign.v1.SceneAlignment"), "SERVING");
    auto c = Client();
    auto job =
        c->Submit(AlignSpec(SceneInline(MakeScene("ok-src")), SceneInline(MakeScene("ok-ref"))));
    ASSERT_TRUE(job.ok()) << job.status().ToString();
    EXPECT_EQ(AwaitTerminal(*c, job->job_id()).state(), v1::JOB_STATE_SUCCEEDED);
  }
};

TEST_F(ServerE2eTest, GrpcUploadSubmitAndFollowReturnsTheMatches) {
  auto c = Client();
  auto uploaded = c->UploadScene(MakeScene("src", 4));
  ASSERT_TRUE(uploaded.ok()) << uploaded.status().ToString();
  EXPECT_TRUE(uploaded->created());
  EXPECT_EQ(uploaded->num_objects(), 4);
  auto job = c->Submit(AlignSpec(SceneByRef(uploaded->scene_ref()),
                                 SceneInline(MakeScene("ref", 3, Eigen::Vector3f(2, 0, 0)))));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  // Both backends answer with the record as admitted, whatever a worker did with it since
  // (over Redis the admission script returns it: RedisJobAdmissionTest.TheAnswerIsTheJobAs...).
  EXPECT_EQ(job->state(), v1::JOB_STATE_QUEUED);
  ASSERT_EQ(job->scene_refs_size(), 2);
  EXPECT_EQ(job->scene_refs(0), uploaded->scene_ref());
  int snapshots = 0;
  auto done = c->Follow(
      job->job_id(), [&](const v1::Job&) { ++snapshots; }, std::chrono::seconds(60));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_GE(snapshots, 1);
  EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED);
  const v1::AlignResult& r = done->result().align();
  ASSERT_EQ(r.matches_size(), 4);
  EXPECT_EQ(r.matches(2).src_id(), 3);
  EXPECT_EQ(r.matches(2).candidates(0).ref_id(), 3);  // sofa -> sofa
  EXPECT_FLOAT_EQ(r.alignment_score(), 1.F);
  EXPECT_TRUE(r.overlapping());
}

TEST_F(ServerE2eTest, TheSameSceneIsStoredOnceWhateverItsObjectOrder) {
  auto c = Client();
  SceneGraph scene = MakeScene("scan", 5);
  auto first = c->UploadScene(scene);
  std::reverse(scene.objects.begin(), scene.objects.end());
  auto second = c->UploadScene(scene);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_TRUE(first->created());
  EXPECT_FALSE(second->created());
  EXPECT_EQ(first->scene_ref(), second->scene_ref());
  auto stored = c->GetScene(first->scene_ref(), true);
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->num_objects(), 5);
  EXPECT_EQ(stored->scene().objects(0).id(), 1);  // canonical order
}

TEST_F(ServerE2eTest, SynchronousCallsGoThroughTheQueue) {
  auto c = Client();
  v1::AlignJob align = AlignSpec(SceneInline(MakeScene("a")), SceneInline(MakeScene("b"))).align();
  auto aligned = c->Align(align, std::chrono::seconds(60));
  ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
  EXPECT_EQ(aligned->matches_size(), 4);
  v1::RegisterJob reg = RegisterSpec(SceneInline(MakeScene("a")),
                                     SceneInline(MakeScene("b", 4, Eigen::Vector3f(0, 0, 3))))
                            .registration();
  auto registered = c->Register(reg, std::chrono::seconds(60));
  ASSERT_TRUE(registered.ok()) << registered.status().ToString();
  EXPECT_TRUE(registered->success());
  ASSERT_EQ(registered->transform().m_size(), 16);
  EXPECT_NEAR(registered->transform().m(11), 3.F, 1e-5);  // z translation
  auto jobs = c->ListJobs({});
  ASSERT_TRUE(jobs.ok());
  EXPECT_EQ(jobs->jobs_size(), 2);  // each call was a job
  v1::OverlapJob overlap;
  *overlap.mutable_source() = SceneInline(MakeScene("a", 4));
  *overlap.mutable_reference() = SceneInline(MakeScene("c", 6));
  overlap.mutable_options()->set_overlap_threshold(0.9F);
  auto checked = c->CheckOverlap(overlap, std::chrono::seconds(60));
  ASSERT_TRUE(checked.ok());
  EXPECT_NEAR(checked->alignment_score(), 4.F / 6.F, 1e-6);
  EXPECT_FALSE(checked->overlapping());
  EXPECT_FLOAT_EQ(checked->threshold(), 0.9F);
}

TEST_F(ServerE2eTest, MosaicProgressIsVisibleAndEveryScenePlaced) {
  auto c = Client();
  std::vector<v1::SceneInput> scenes;
  for (int i = 0; i < 12; ++i) {
    auto up = c->UploadScene(
        MakeScene("part" + std::to_string(i), 3, Eigen::Vector3f(0, static_cast<float>(i), 0)));
    ASSERT_TRUE(up.ok());
    scenes.push_back(SceneByRef(up->scene_ref()));
  }
  v1::MosaicOptions options;
  options.set_origin_index(5);
  options.set_method(v1::MOSAIC_METHOD_TO_ORIGIN);  // the paper's protocol: 11 pairs
  auto job = c->Submit(MosaicSpec(scenes, options));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  int max_total = 0;
  auto done = c->Follow(
      job->job_id(),
      [&](const v1::Job& j) { max_total = std::max(max_total, j.progress().total()); },
      std::chrono::seconds(60));
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(max_total, 11);
  EXPECT_EQ(done->progress().done(), 11);
  const v1::MosaicResult& m = done->result().mosaic();
  ASSERT_EQ(m.poses_size(), 12);
  EXPECT_EQ(m.unplaced_size(), 0);
  EXPECT_NEAR(m.poses(9).pose().m(7), -4.F, 1e-5);  // scene 9 is 4 m further along y than 5
}

// Scene i sees the objects `labels` of one room, each at a fixed place in the room, from its
// own frame: the room's frame moved by -shift (so scene i's pose in the room is +shift).
SceneGraph RoomView(const std::string& id, const std::vector<std::string>& labels,
                    const Eigen::Vector3f& shift) {
  static const std::vector<std::string> kRoom = {"chair", "table", "lamp", "sofa",
                                                 "bed",   "door",  "desk", "shelf"};
  SceneGraph scene;
  scene.scene_id = id;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const auto place = std::find(kRoom.begin(), kRoom.end(), labels[i]) - kRoom.begin();
    SceneObject o;
    o.id = static_cast<std::int32_t>(i + 1);
    o.label = labels[i];
    for (int k = 0; k < 8; ++k) {
      o.points.xyz.emplace_back(Eigen::Vector3f(1.5F * static_cast<float>(place),
                                                0.3F * static_cast<float>(place % 3),
                                                0.1F * static_cast<float>(k)) -
                                shift);
    }
    scene.objects.push_back(std::move(o));
  }
  for (std::size_t i = 1; i < labels.size(); ++i) {
    scene.relationships.push_back(
        {static_cast<std::int32_t>(i), static_cast<std::int32_t>(i + 1), 1});
  }
  return scene;
}

// Views of one room: 2 and 3 share nothing with the origin 0; 1 overlaps 0, 2 and 3, and 2
// overlaps 3 (a loop 1-2-3 that verifies those edges). The global mosaic (the default) screens
// every pair, registers the candidates, and places 2 and 3 through their neighbours; the paper's
// protocol cannot place them.
TEST_F(ServerE2eTest, GlobalMosaicPlacesScenesThatDoNotOverlapTheOriginThroughNeighbours) {
  auto c = Client();
  const std::vector<Eigen::Vector3f> shifts = {
      {0.F, 0.F, 0.F}, {2.F, -1.F, 0.F}, {5.F, 1.F, 0.F}, {7.F, 0.5F, 0.F}};
  const std::vector<std::vector<std::string>> labels = {{"chair", "table", "lamp"},
                                                        {"lamp", "sofa", "bed"},
                                                        {"bed", "door", "desk"},
                                                        {"desk", "shelf", "sofa"}};
  std::vector<v1::SceneInput> scenes;
  for (std::size_t i = 0; i < shifts.size(); ++i) {
    auto up = c->UploadScene(RoomView("view" + std::to_string(i), labels[i], shifts[i]));
    ASSERT_TRUE(up.ok()) << up.status().ToString();
    scenes.push_back(SceneByRef(up->scene_ref()));
  }
  // Each pair of views shares one or two objects: every edge is strong only without the
  // evidence bar (its rule has its own tests, mosaic_test.cpp).
  v1::MosaicOptions options;
  options.mutable_pose_graph()->set_min_consistent_pairs(0);
  auto job = c->Submit(MosaicSpec(scenes, options));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  auto done = c->WaitJob(job->job_id(), std::chrono::seconds(60));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  ASSERT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED) << done->error().message();
  const v1::MosaicResult& m = done->result().mosaic();
  EXPECT_EQ(m.method(), v1::MOSAIC_METHOD_GLOBAL);
  EXPECT_EQ(m.screened_pairs(), 6);
  EXPECT_EQ(done->progress().total(), m.candidate_pairs());
  EXPECT_EQ(done->progress().done(), m.candidate_pairs());
  ASSERT_EQ(m.poses_size(), 4);
  EXPECT_EQ(m.unplaced_size(), 0);
  for (std::size_t i = 0; i < shifts.size(); ++i) {
    const v1::ScenePose& p = m.poses(static_cast<int>(i));
    ASSERT_TRUE(p.placed()) << i;
    EXPECT_EQ(p.component(), 0);
    EXPECT_NEAR(p.pose().m(3), shifts[i].x(), 1e-4) << i;
    EXPECT_NEAR(p.pose().m(7), shifts[i].y(), 1e-4) << i;
  }
  // No edge joins 2 or 3 to the origin: they were placed through chains.
  for (const v1::MosaicEdge& e : m.edges()) {
    EXPECT_TRUE(e.registration().success());
    EXPECT_TRUE(e.residual().evaluated());
    EXPECT_LT(e.residual().translation_m(), 1e-3F);
    const bool to_origin = e.src_index() == 0 || e.ref_index() == 0;
    const bool far = e.src_index() >= 2 || e.ref_index() >= 2;
    EXPECT_FALSE(to_origin && far) << e.src_index() << " -> " << e.ref_index();
  }
  EXPECT_TRUE(m.rejected_edges().empty());
  // The pairs of each stage are counted.
  httplib::Client http("127.0.0.1", RestPort());
  const std::string metrics = http.Get("/metrics")->body;
  EXPECT_EQ(Sample(metrics, "sgalign_mosaic_pairs_total{stage=\"screened\"}"), 6);
  EXPECT_EQ(Sample(metrics, "sgalign_mosaic_pairs_total{stage=\"candidate\"}"),
            m.candidate_pairs());
  EXPECT_EQ(Sample(metrics, "sgalign_mosaic_pairs_total{stage=\"kept\"}"), m.edges_size());
  EXPECT_EQ(Sample(metrics, "sgalign_mosaic_pairs_total{stage=\"failed\"}"), m.failed_pairs());

  // The paper's protocol on the same batch: only the scene that overlaps the origin is placed.
  v1::MosaicOptions to_origin;
  to_origin.set_method(v1::MOSAIC_METHOD_TO_ORIGIN);
  auto paper = c->Submit(MosaicSpec(scenes, to_origin));
  ASSERT_TRUE(paper.ok());
  auto paper_done = c->WaitJob(paper->job_id(), std::chrono::seconds(60));
  ASSERT_TRUE(paper_done.ok());
  const v1::MosaicResult& pm = paper_done->result().mosaic();
  EXPECT_EQ(pm.method(), v1::MOSAIC_METHOD_TO_ORIGIN);
  EXPECT_TRUE(pm.poses(1).placed());
  EXPECT_FALSE(pm.poses(2).placed());
  EXPECT_FALSE(pm.poses(3).placed());
}

TEST_F(ServerE2eTest, RestFacadeServesTheSameHandlers) {
  httplib::Client http("127.0.0.1", RestPort());
  v1::UploadSceneRequest upload;
  SceneToProto(MakeScene("rest-src", 4), upload.mutable_scene());
  auto up = http.Post("/v1/scenes", Json(upload), "application/json");
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 200) << up->body;
  const auto uploaded = FromJson<v1::UploadSceneResponse>(up->body);
  EXPECT_TRUE(uploaded.created());

  v1::SubmitJobRequest submit;
  *submit.mutable_spec() =
      AlignSpec(SceneByRef(uploaded.scene_ref()), SceneInline(MakeScene("rest-ref")));
  auto posted = http.Post("/v1/jobs", Json(submit), "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 200) << posted->body;
  const auto job = FromJson<v1::Job>(posted->body);
  auto waited = http.Get("/v1/jobs/" + job.job_id() + ":wait?timeout=30s");
  ASSERT_TRUE(waited);
  auto done = FromJson<v1::Job>(waited->body);
  while (done.state() < v1::JOB_STATE_SUCCEEDED) {
    done = FromJson<v1::Job>(http.Get("/v1/jobs/" + job.job_id() + ":wait?timeout=30s")->body);
  }
  EXPECT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(done.result().align().matches_size(), 4);
  auto got = http.Get("/v1/jobs/" + job.job_id());
  EXPECT_EQ(FromJson<v1::Job>(got->body).job_id(), job.job_id());
  auto listed = http.Get("/v1/jobs?state=succeeded&kind=align");
  ASSERT_EQ(listed->status, 200) << listed->body;
  EXPECT_EQ(FromJson<v1::ListJobsResponse>(listed->body).jobs_size(), 1);

  // The synchronous call.
  v1::AlignJob align =
      AlignSpec(SceneByRef(uploaded.scene_ref()), SceneInline(MakeScene("r2"))).align();
  auto sync = http.Post("/v1/align?timeout=60s", Json(align), "application/json");
  ASSERT_TRUE(sync);
  ASSERT_EQ(sync->status, 200) << sync->body;
  EXPECT_EQ(FromJson<v1::AlignResult>(sync->body).matches_size(), 4);

  // Errors: the HTTP status of the gRPC code, and the code in the body.
  auto unknown = http.Get("/v1/jobs/job-doesnotexist");
  EXPECT_EQ(unknown->status, 404);
  EXPECT_EQ(nlohmann::json::parse(unknown->body)["code"], 5);
  auto misspelt = http.Post("/v1/jobs", R"({"spec": {"algin": {}}})", "application/json");
  EXPECT_EQ(misspelt->status, 400);
  EXPECT_EQ(nlohmann::json::parse(misspelt->body)["status"], "INVALID_ARGUMENT");
  EXPECT_EQ(http.Get("/healthz")->status, 200);
  EXPECT_EQ(http.Get("/readyz")->status, 200);
}

// Each malformed scene of the foundation's validation, and a few of the service's own checks.
struct BadScene {
  const char* name;
  std::function<void(v1::SceneGraph*)> spoil;
  StatusCode code;
  const char* message_part;
};

class MalformedSceneTest : public ServerE2eTest, public ::testing::WithParamInterface<BadScene> {};

TEST_P(MalformedSceneTest, IsRejectedWithTheRightCodeAndTheServerStaysHealthy) {
  Configure([](AlignmentServerOptions* o, EmbeddedQueueOptions*) {
    o->api.limits.scene.max_objects = 20;
    o->api.limits.scene.max_points_per_object = 100;
    o->api.limits.scene.max_relationships = 50;
  });
  v1::SceneGraph scene;
  SceneToProto(MakeScene("bad-scan", 4), &scene);
  GetParam().spoil(&scene);
  auto c = Client();
  // As an upload ...
  v1::UploadSceneRequest request;
  *request.mutable_scene() = scene;
  auto up = [&] {
    grpc::ClientContext ctx;
    auto channel = grpc::CreateChannel(GrpcAddress(), grpc::InsecureChannelCredentials());
    auto stub = v1::SceneAlignment::NewStub(channel);
    v1::UploadSceneResponse response;
    return stub->UploadScene(&ctx, request, &response);
  }();
  EXPECT_EQ(static_cast<int>(up.error_code()), static_cast<int>(GetParam().code))
      << up.error_message();
  EXPECT_NE(up.error_message().find(GetParam().message_part), std::string::npos)
      << up.error_message();
  // ... and inline in a job: nothing is stored, nothing queued.
  v1::SceneInput bad;
  *bad.mutable_scene() = scene;
  auto job = c->Submit(AlignSpec(bad, SceneInline(MakeScene("fine"))));
  EXPECT_EQ(job.status().code(), GetParam().code) << job.status().ToString();
  auto jobs = c->ListJobs({});
  ASSERT_TRUE(jobs.ok());
  EXPECT_EQ(jobs->jobs_size(), 0);
  ExpectHealthyAndServing();
}

INSTANTIATE_TEST_SUITE_P(
    Validation, MalformedSceneTest,
    ::testing::Values(
        BadScene{"EmptyGraph",
                 [](v1::SceneGraph* s) {
                   s->clear_objects();
                   s->clear_relationships();
                 },
                 StatusCode::kInvalidArgument, "no objects"},
        BadScene{"DuplicateObjectId", [](v1::SceneGraph* s) { s->mutable_objects(1)->set_id(1); },
                 StatusCode::kInvalidArgument, "duplicate object id 1"},
        BadScene{"UnknownSubject",
                 [](v1::SceneGraph* s) { s->mutable_relationships(0)->set_subject_id(77); },
                 StatusCode::kInvalidArgument, "subject 77"},
        BadScene{"UnknownObject",
                 [](v1::SceneGraph* s) { s->mutable_relationships(0)->set_object_id(-3); },
                 StatusCode::kInvalidArgument, "object -3"},
        BadScene{"UnknownPredicate",
                 [](v1::SceneGraph* s) { s->mutable_relationships(0)->set_predicate(41); },
                 StatusCode::kInvalidArgument, "unknown predicate index 41"},
        BadScene{"NanPoint",
                 [](v1::SceneGraph* s) {
                   s->mutable_objects(2)->mutable_points()->set_xyz(
                       4, std::numeric_limits<float>::quiet_NaN());
                 },
                 StatusCode::kInvalidArgument, "non-finite"},
        BadScene{"InfinitePoint",
                 [](v1::SceneGraph* s) {
                   s->mutable_objects(0)->mutable_points()->set_xyz(
                       0, std::numeric_limits<float>::infinity());
                 },
                 StatusCode::kInvalidArgument, "non-finite"},
        BadScene{
            "AbsurdCoordinate",
            [](v1::SceneGraph* s) { s->mutable_objects(0)->mutable_points()->set_xyz(1, 3e7F); },
            StatusCode::kInvalidArgument, "exceeds"},
        BadScene{"GraphOnlyObjectWithANonFiniteCentroid",
                 [](v1::SceneGraph* s) {
                   s->mutable_objects(3)->clear_points();
                   s->mutable_objects(3)->mutable_centroid()->set_x(std::nanf(""));
                 },
                 StatusCode::kInvalidArgument, "centroid is not finite"},
        BadScene{"BoxRotationThatIsNotARotation",
                 [](v1::SceneGraph* s) {
                   for (int k = 0; k < 9; ++k)
                     s->mutable_objects(2)->mutable_box()->add_rotation(1.F);
                 },
                 StatusCode::kInvalidArgument, "is not a rotation"},
        BadScene{"BoxRotationOfFiveValues",
                 [](v1::SceneGraph* s) {
                   for (int k = 0; k < 5; ++k)
                     s->mutable_objects(2)->mutable_box()->add_rotation(0.F);
                 },
                 StatusCode::kInvalidArgument, "box rotation has 5 values"},
        BadScene{"XyzNotTriples",
                 [](v1::SceneGraph* s) { s->mutable_objects(1)->mutable_points()->add_xyz(0.F); },
                 StatusCode::kInvalidArgument, "not a multiple of 3"},
        BadScene{"ColourCountMismatch",
                 [](v1::SceneGraph* s) {
                   s->mutable_objects(1)->mutable_points()->mutable_rgb()->append("abc");
                 },
                 StatusCode::kInvalidArgument, "rgb"},
        BadScene{"EmptyLabel", [](v1::SceneGraph* s) { s->mutable_objects(0)->set_label(""); },
                 StatusCode::kInvalidArgument, "empty label"},
        BadScene{"HugeLabel",
                 [](v1::SceneGraph* s) { s->mutable_objects(0)->set_label(std::string(300, 'x')); },
                 StatusCode::kInvalidArgument, "label of 300 bytes"},
        BadScene{"UnknownAttributeKind",
                 [](v1::SceneGraph* s) {
                   auto* a = s->mutable_objects(0)->add_attributes();
                   a->set_kind("flavour");
                   a->add_words("sweet");
                 },
                 StatusCode::kInvalidArgument, "unknown attribute kind 'flavour'"},
        BadScene{"RepeatedAttributeKind",
                 [](v1::SceneGraph* s) {
                   auto* a = s->mutable_objects(0)->add_attributes();
                   a->set_kind("color");
                 },
                 StatusCode::kInvalidArgument, "given twice"},
        BadScene{"ScanCloudIdsMismatch",
                 [](v1::SceneGraph* s) {
                   for (int i = 0; i < 6; ++i)
                     s->mutable_scan_cloud()->mutable_points()->add_xyz(0.5F);
                   s->mutable_scan_cloud()->add_object_ids(1);
                 },
                 StatusCode::kInvalidArgument, "instance ids"},
        BadScene{"TooManyObjects",
                 [](v1::SceneGraph* s) {
                   for (int i = 0; i < 30; ++i) {
                     auto* o = s->add_objects();
                     *o = s->objects(0);
                     o->set_id(100 + i);
                   }
                 },
                 StatusCode::kResourceExhausted, "exceed the limit of 20"},
        BadScene{"TooManyPointsInAnObject",
                 [](v1::SceneGraph* s) {
                   for (int i = 0; i < 300; ++i)
                     s->mutable_objects(0)->mutable_points()->add_xyz(0.1F);
                   s->mutable_objects(0)->mutable_points()->clear_rgb();
                 },
                 StatusCode::kResourceExhausted, "per-object limit"},
        BadScene{"TooManyRelationships",
                 [](v1::SceneGraph* s) {
                   for (int i = 0; i < 60; ++i) {
                     auto* r = s->add_relationships();
                     r->set_subject_id(1);
                     r->set_object_id(2);
                   }
                 },
                 StatusCode::kResourceExhausted, "relationships exceed"}),
    [](const ::testing::TestParamInfo<BadScene>& param_info) {
      return std::string(param_info.param.name);
    });

TEST_F(ServerE2eTest, OversizeMessagesAreResourceExhaustedOverGrpcAndRest) {
  Configure([](AlignmentServerOptions* o, EmbeddedQueueOptions*) {
    o->api.limits.max_message_bytes = 1U << 20;
  });
  auto c = Client();
  auto huge = c->UploadScene(MakeScene("huge", 4, Eigen::Vector3f::Zero(), 40'000));  // ~2 MB
  EXPECT_EQ(huge.status().code(), StatusCode::kResourceExhausted) << huge.status().ToString();
  v1::UploadSceneRequest upload;
  SceneToProto(MakeScene("huge", 4, Eigen::Vector3f::Zero(), 40'000), upload.mutable_scene());
  httplib::Client http("127.0.0.1", RestPort());
  auto rest = http.Post("/v1/scenes", Json(upload), "application/json");
  ASSERT_TRUE(rest);
  EXPECT_EQ(rest->status, 413);
  ExpectHealthyAndServing();
}

TEST_F(ServerE2eTest, UnknownIdsAreNotFoundAndMalformedOnesInvalid) {
  auto c = Client();
  EXPECT_EQ(c->GetJob("job-0000").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(c->CancelJob("job-0000").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(c->WaitJob("job-0000", milliseconds(100)).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(c->GetJob("").status().code(), StatusCode::kInvalidArgument);
  const std::string missing = "sha256:" + std::string(64, 'a');
  auto job = c->Submit(AlignSpec(SceneByRef(missing), SceneInline(MakeScene("x"))));
  EXPECT_EQ(job.status().code(), StatusCode::kNotFound);
  EXPECT_NE(job.status().message().find("spec.align.source"), std::string::npos);
  EXPECT_EQ(c->Submit(AlignSpec(SceneByRef("sha256:nothex"), SceneInline(MakeScene("x"))))
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(c->Submit(v1::JobSpec{}).status().code(), StatusCode::kInvalidArgument);
  v1::AlignOptions bad_k;
  bad_k.set_top_k(0);
  EXPECT_EQ(c->Submit(AlignSpec(SceneInline(MakeScene("a")), SceneInline(MakeScene("b")), bad_k))
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  v1::JobSpec one = MosaicSpec({SceneInline(MakeScene("alone"))});
  EXPECT_EQ(c->Submit(one).status().code(), StatusCode::kInvalidArgument);
  ExpectHealthyAndServing();
}

TEST_F(ServerE2eTest, BadTokensAreUnauthenticatedAndGoodOnesPass) {
  const std::string token = "a-long-enough-test-token-123";
  Configure([token](AlignmentServerOptions* o, EmbeddedQueueOptions*) {
    o->auth = *TokenAuthenticator::Create("", token);
  });
  EXPECT_EQ(Client()->ListJobs({}).status().code(), StatusCode::kUnauthenticated);
  EXPECT_EQ(Client("wrong-token-wrong-token")->ListJobs({}).status().code(),
            StatusCode::kUnauthenticated);
  auto good = Client(token);
  EXPECT_TRUE(good->ListJobs({}).ok());
  httplib::Client http("127.0.0.1", RestPort());
  EXPECT_EQ(http.Get("/v1/jobs")->status, 401);
  EXPECT_EQ(http.Get("/v1/jobs", {{"Authorization", "Bearer " + token}})->status, 200);
  EXPECT_EQ(http.Get("/metrics")->status, 200);  // probes need no token
  EXPECT_EQ(testing::HealthStatus(GrpcAddress(), ""), "SERVING");
  auto job = good->Submit(AlignSpec(SceneInline(MakeScene("a")), SceneInline(MakeScene("b"))));
  ASSERT_TRUE(job.ok());
  EXPECT_EQ(AwaitTerminal(*good, job->job_id()).state(), v1::JOB_STATE_SUCCEEDED);
}

TEST_F(ServerE2eTest, FullQueueIsResourceExhaustedAndNothingAcceptedIsDropped) {
  Configure([](AlignmentServerOptions* o, EmbeddedQueueOptions* q) {
    q->max_depth = 3;
    o->worker_slots = 1;
  });
  pipeline_.Close();
  auto c = Client();
  auto src = c->UploadScene(MakeScene("s"));
  auto ref = c->UploadScene(MakeScene("r"));
  std::vector<std::string> accepted;
  Status refused;
  for (int i = 0; i < 10 && refused.ok(); ++i) {
    auto job = c->Submit(AlignSpec(SceneByRef(src->scene_ref()), SceneByRef(ref->scene_ref())));
    if (job.ok()) {
      accepted.push_back(job->job_id());
    } else {
      refused = job.status();
    }
  }
  EXPECT_EQ(accepted.size(), 3U);
  EXPECT_EQ(refused.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(refused.message().find("full"), std::string::npos);
  pipeline_.Open();
  for (const std::string& id : accepted) {
    EXPECT_EQ(AwaitTerminal(*c, id).state(), v1::JOB_STATE_SUCCEEDED);
  }
  auto jobs = c->ListJobs({});
  EXPECT_EQ(jobs->jobs_size(), 3);  // the refused submit left no job behind
}

TEST_F(ServerE2eTest, CancelEndsQueuedAndRunningJobsAndOthersAreUnaffected) {
  Configure([](AlignmentServerOptions* o, EmbeddedQueueOptions*) { o->worker_slots = 1; });
  pipeline_.Close();
  auto c = Client();
  auto spec = AlignSpec(SceneInline(MakeScene("s")), SceneInline(MakeScene("r")));
  auto running = c->Submit(spec);
  auto queued = c->Submit(spec);
  auto other = c->Submit(spec);
  ASSERT_TRUE(running.ok() && queued.ok() && other.ok());
  while (pipeline_.waiting() == 0) std::this_thread::sleep_for(milliseconds(2));
  auto cancelled_queued = c->CancelJob(queued->job_id());
  auto cancelled_running = c->CancelJob(running->job_id());
  ASSERT_TRUE(cancelled_queued.ok() && cancelled_running.ok());
  EXPECT_EQ(cancelled_queued->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(cancelled_running->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(cancelled_running->error().code_name(), "CANCELLED");
  pipeline_.Open();
  EXPECT_EQ(AwaitTerminal(*c, other->job_id()).state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(c->GetJob(running->job_id())->state(), v1::JOB_STATE_CANCELLED);  // result dropped
  EXPECT_EQ(c->GetJob(queued->job_id())->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(pipeline_.calls(), 2);  // the queued job never ran
  // Cancelling a finished job changes nothing.
  EXPECT_EQ(c->CancelJob(other->job_id())->state(), v1::JOB_STATE_SUCCEEDED);
}

TEST_F(ServerE2eTest, SyncCallPastItsDeadlineIsDeadlineExceededAndItsJobCancelled) {
  pipeline_.Close();
  auto c = Client();
  v1::AlignJob align = AlignSpec(SceneInline(MakeScene("s")), SceneInline(MakeScene("r"))).align();
  auto late = c->Align(align, milliseconds(300));
  EXPECT_EQ(late.status().code(), StatusCode::kDeadlineExceeded);
  auto jobs = c->ListJobs({});
  ASSERT_EQ(jobs->jobs_size(), 1);
  EXPECT_EQ(AwaitTerminal(*c, jobs->jobs(0).job_id()).state(), v1::JOB_STATE_CANCELLED);
  pipeline_.Open();
  ExpectHealthyAndServing();
}

TEST_F(ServerE2eTest, JobTimeoutAndWaitTimeoutAreHonoured) {
  pipeline_.Close();
  auto c = Client();
  client::SubmitOptions options;
  options.job_timeout = milliseconds(200);
  auto job =
      c->Submit(AlignSpec(SceneInline(MakeScene("s")), SceneInline(MakeScene("r"))), options);
  ASSERT_TRUE(job.ok());
  EXPECT_TRUE(job->has_deadline());
  // A wait that times out returns the job as it is, not an error.
  auto waited = c->WaitJob(job->job_id(), milliseconds(50));
  ASSERT_TRUE(waited.ok());
  EXPECT_LT(waited->state(), v1::JOB_STATE_SUCCEEDED);
  pipeline_.Open();
  const v1::Job done = AwaitTerminal(*c, job->job_id());
  // Depending on when the worker got to it, the job ran out of time before or during its run;
  // either way it failed with DEADLINE_EXCEEDED, unless it finished within its 200 ms.
  if (done.state() == v1::JOB_STATE_FAILED) {
    EXPECT_EQ(done.error().code_name(), "DEADLINE_EXCEEDED");
  } else {
    EXPECT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED);
  }
}

TEST_F(ServerE2eTest, IdempotencyKeyReturnsTheSameJob) {
  auto c = Client();
  auto spec = AlignSpec(SceneInline(MakeScene("s")), SceneInline(MakeScene("r")));
  client::SubmitOptions options;
  options.idempotency_key = "upload-batch-42";
  auto first = c->Submit(spec, options);
  auto second = c->Submit(spec, options);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_EQ(first->job_id(), second->job_id());
  auto other = AlignSpec(SceneInline(MakeScene("s")), SceneInline(MakeScene("different", 5)));
  EXPECT_EQ(c->Submit(other, options).status().code(), StatusCode::kAlreadyExists);
  options.idempotency_key = "has spaces";
  EXPECT_EQ(c->Submit(spec, options).status().code(), StatusCode::kInvalidArgument);
  AwaitTerminal(*c, first->job_id());
  EXPECT_EQ(c->ListJobs({})->jobs_size(), 1);
  EXPECT_EQ(pipeline_.calls(), 1);
}

TEST_F(ServerE2eTest, MetricsScrapeShowsASubmittedJobMoveCountersAndHistograms) {
  httplib::Client http("127.0.0.1", RestPort());
  const std::string before = http.Get("/metrics")->body;
  auto c = Client();
  auto job = c->Submit(AlignSpec(SceneInline(MakeScene("s")), SceneInline(MakeScene("r"))));
  ASSERT_TRUE(job.ok());
  ASSERT_EQ(AwaitTerminal(*c, job->job_id()).state(), v1::JOB_STATE_SUCCEEDED);
  // A worker stores the job's end before it settles the job's queue task (a crash between the
  // two must not lose the end), so the scrape waits, 30 s at most, for the queue to settle.
  std::string after = http.Get("/metrics")->body;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (Sample(after, "sgalign_queue_depth") != 0 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    after = http.Get("/metrics")->body;
  }
  auto grew = [&](const std::string& series) {
    return Sample(after, series) - Sample(before, series);
  };
  EXPECT_EQ(grew("sgalign_jobs_submitted_total{kind=\"align\"}"), 1);
  EXPECT_EQ(grew("sgalign_jobs_completed_total{kind=\"align\",outcome=\"succeeded\"}"), 1);
  EXPECT_EQ(grew("sgalign_job_run_seconds_count{kind=\"align\"}"), 1);
  EXPECT_EQ(grew("sgalign_job_queue_wait_seconds_count{kind=\"align\"}"), 1);
  EXPECT_EQ(grew("sgalign_requests_total{code=\"OK\",rpc=\"SubmitJob\"}"), 1);
  EXPECT_EQ(grew("sgalign_scenes_uploaded_total{created=\"true\"}"), 2);
  EXPECT_EQ(Sample(after, "sgalign_scene_store_scenes"), 2);
  EXPECT_EQ(Sample(after, "sgalign_workers"), 2);
  EXPECT_EQ(Sample(after, "sgalign_queue_depth"), 0);
  EXPECT_EQ(grew("sgalign_scene_cache_misses_total"), 2);
  (void)c->GetJob("job-none");
  EXPECT_EQ(Sample(http.Get("/metrics")->body,
                   "sgalign_requests_total{code=\"NOT_FOUND\",rpc=\"GetJob\"}"),
            1);
}

TEST_F(ServerE2eTest, MetricsCountRegistrationsByWhereTheTransformCameFrom) {
  httplib::Client http("127.0.0.1", RestPort());
  const std::string before = http.Get("/metrics")->body;
  auto c = Client();
  v1::RegisterJob reg = RegisterSpec(SceneInline(MakeScene("a")),
                                     SceneInline(MakeScene("b", 4, Eigen::Vector3f(0, 0, 3))))
                            .registration();
  auto registered = c->Register(reg, std::chrono::seconds(60));
  ASSERT_TRUE(registered.ok()) << registered.status().ToString();
  ASSERT_TRUE(registered->success());
  const std::string after = http.Get("/metrics")->body;
  const std::string series =
      "sgalign_registrations_total{outcome=\"success\",seed=\"" + registered->seed() + "\"}";
  EXPECT_EQ(Sample(after, series) - Sample(before, series), 1) << series;
}

TEST_F(ServerE2eTest, HealthCheckingAndReflectionAreServed) {
  EXPECT_EQ(testing::HealthStatus(GrpcAddress(), "sgalign.v1.SceneAlignment"), "SERVING");
  const std::string services = testing::ReflectionServiceList(GrpcAddress());
  EXPECT_NE(services.find("sgalign.v1.SceneAlignment"), std::string::npos);
  EXPECT_NE(services.find("grpc.health.v1.Health"), std::string::npos);
}

TEST_F(ServerE2eTest, TlsIsServedWhenConfigured) {
  const std::string dir = ::testing::TempDir() + "sgalign-tls-" + std::to_string(::getpid());
  const std::string make_cert =
      "mkdir -p " + dir +
      " && openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost"
      " -addext subjectAltName=IP:127.0.0.1 -keyout " +
      dir + "/key.pem -out " + dir + "/cert.pem >/dev/null 2>&1";
  if (std::system(make_cert.c_str()) != 0) GTEST_SKIP() << "no openssl tool to make a certificate";
  Configure([dir](AlignmentServerOptions* o, EmbeddedQueueOptions*) {
    o->tls = TlsFiles{dir + "/cert.pem", dir + "/key.pem", ""};
  });
  client::ClientOptions options;
  options.server = GrpcAddress();
  options.tls_ca_file = dir + "/cert.pem";
  auto secure = std::move(client::AlignmentClient::Connect(options)).value();
  auto listed = secure->ListJobs({});
  EXPECT_TRUE(listed.ok()) << listed.status().ToString();
  client::ClientOptions plain_options;
  plain_options.server = GrpcAddress();
  plain_options.call_timeout = std::chrono::seconds(5);
  auto plain = std::move(client::AlignmentClient::Connect(plain_options)).value();
  EXPECT_EQ(plain->ListJobs({}).status().code(), StatusCode::kUnavailable);
  httplib::SSLClient https("127.0.0.1", RestPort());
  https.set_ca_cert_path((dir + "/cert.pem").c_str());
  https.enable_server_certificate_verification(true);
  auto res = https.Get("/healthz");
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
  std::filesystem::remove_all(dir);
}

TEST_F(ServerE2eTest, ShutdownMarksTheServerNotReady) {
  Server();
  EXPECT_TRUE(Server().Ready().ok());
  Server().Shutdown(milliseconds(100));
  EXPECT_EQ(Server().Ready().code(), StatusCode::kUnavailable);
}

TEST_F(ServerE2eTest, ShutdownRefusesSubmitsWhileTheWorkersStillRunAcceptedJobs) {
  auto c = Client();
  auto accepted = c->Submit(
      AlignSpec(SceneInline(MakeScene("before-src")), SceneInline(MakeScene("before-ref"))));
  ASSERT_TRUE(accepted.ok()) << accepted.status().ToString();
  // The first step of Shutdown(): from here on no job is accepted that no worker would run.
  Server().api().StopAcceptingJobs();
  auto refused = c->Submit(
      AlignSpec(SceneInline(MakeScene("after-src")), SceneInline(MakeScene("after-ref"))));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kUnavailable);
  httplib::Client rest("127.0.0.1", RestPort());
  auto posted = rest.Post("/v1/jobs", "{}", "application/json");
  ASSERT_TRUE(posted);
  EXPECT_EQ(posted->status, 503) << posted->body;
  // What was accepted still runs to the end.
  auto done = c->WaitJob(accepted->job_id(), std::chrono::seconds(30));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED);
}

}  // namespace
}  // namespace sgalign::service

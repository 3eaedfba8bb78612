// Change detection end to end: the whole server in-process on free loopback ports (embedded
// queue, in-process workers, the label-matching test pipeline, whose registration is the mean
// offset of label-matched centres), driven over gRPC with the client library and over REST. The
// rescan of a constructed room (tests/support/rescan_scenes.h) has one object moved, one removed,
// one added and one relabelled; the label pipeline's registration is biased by the moved object,
// which the classification's refinement on the objects in place takes out.
#include <chrono>
#include <string>

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "client/lib/job_report.h"
#include "service/api/job_codec.h"
#include "service/api/scene_codec.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/service/server_fixture.h"
#include "tests/support/rescan_scenes.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::service {
namespace {

using client::ChangesSpec;
using client::SceneByRef;
using client::SceneInline;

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

class ChangesE2eTest : public testing::ServerFixture {
 protected:
  void SetUp() override {
    // A pure translation: the label pipeline's registration has no rotation.
    Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
    t.block<3, 1>(0, 3) = Eigen::Vector3f(1.5F, -2.F, 0.1F);
    // The moved object pushed 0.3 m and turned 0.3 rad: the label pipeline's registration, the
    // mean offset of the matched centres, is off by about a fifth of that (it matches the moved
    // object too), within what the refinement on the objects in place takes out.
    room_ = MakeSyntheticRescan(t, 11, 12, Eigen::Vector3f(-0.25F, 0.15F, 0.F), 0.3F);
  }

  v1::Job AwaitTerminal(client::AlignmentClient& c, const std::string& id) {
    for (;;) {
      auto job = c.WaitJob(id, std::chrono::seconds(30));
      EXPECT_TRUE(job.ok()) << job.status().ToString();
      if (!job.ok() || job->state() >= v1::JOB_STATE_SUCCEEDED) return job.ok() ? *job : v1::Job{};
    }
  }

  void ExpectTheKnownChanges(const v1::ChangesResult& r) {
    ASSERT_TRUE(r.registered()) << r.registration().failure_reason();
    EXPECT_EQ(r.counts().unchanged(), 4);
    EXPECT_EQ(r.counts().moved(), 1);
    EXPECT_EQ(r.counts().removed(), 1);
    EXPECT_EQ(r.counts().added(), 1);
    EXPECT_EQ(r.counts().relabelled(), 1);
    ASSERT_EQ(r.objects_size(), 8);
    for (const v1::ObjectChange& o : r.objects()) {
      switch (o.change()) {
        case v1::CHANGE_CLASS_MOVED: {
          EXPECT_EQ(o.reference_id(), 4);
          EXPECT_EQ(o.rescan_id(), 4);
          auto motion = TransformFromProto(o.motion());
          ASSERT_TRUE(motion.ok());
          EXPECT_LT(RelativeRotationErrorDeg(*motion, room_.motion), 3.0);
          const Eigen::Vector3f& c = room_.moved_centre;
          EXPECT_LT((TransformPoint(*motion, c) - TransformPoint(room_.motion, c)).norm(), 0.05F);
          break;
        }
        case v1::CHANGE_CLASS_REMOVED:
          EXPECT_EQ(o.reference_id(), 6);
          EXPECT_FALSE(o.has_rescan_id());
          break;
        case v1::CHANGE_CLASS_ADDED:
          EXPECT_EQ(o.rescan_id(), 9);
          EXPECT_FALSE(o.has_reference_id());
          break;
        case v1::CHANGE_CLASS_RELABELLED:
          EXPECT_EQ(o.reference_id(), 7);
          EXPECT_EQ(o.reference_label(), "pillow");
          EXPECT_EQ(o.rescan_label(), "cushion");
          break;
        default:
          EXPECT_EQ(o.change(), v1::CHANGE_CLASS_UNCHANGED);
          EXPECT_EQ(o.reference_id(), o.rescan_id());
      }
    }
    auto transform = TransformFromProto(r.transform());
    ASSERT_TRUE(transform.ok());
    EXPECT_LT(RelativeTranslationErrorCm(*transform, room_.rescan_to_reference), 2.0);
  }

  SyntheticRescan room_;
};

TEST_F(ChangesE2eTest, AChangesJobClassifiesEveryObjectOverGrpc) {
  auto c = Client();
  auto reference = c->UploadScene(room_.reference);
  auto rescan = c->UploadScene(room_.rescan);
  ASSERT_TRUE(reference.ok() && rescan.ok());
  auto job =
      c->Submit(ChangesSpec(SceneByRef(reference->scene_ref()), SceneByRef(rescan->scene_ref())));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  EXPECT_EQ(job->kind(), v1::JOB_KIND_CHANGES);
  const v1::Job done = AwaitTerminal(*c, job->job_id());
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error().message();
  ASSERT_TRUE(done.result().has_changes());
  ExpectTheKnownChanges(done.result().changes());
  ASSERT_EQ(done.scene_refs_size(), 2);
  EXPECT_EQ(done.scene_refs(0), reference->scene_ref());
  EXPECT_EQ(done.scene_refs(1), rescan->scene_ref());

  // What `sgalign changes` prints: the counts, and the changed objects only.
  const std::string report = client::FormatChangesResult(done.result().changes());
  EXPECT_NE(report.find("4 unchanged, 1 moved, 1 removed, 1 added, 1 relabelled"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("pillow -> cushion"), std::string::npos) << report;
  EXPECT_EQ(report.find("unchanged  "), std::string::npos) << report;

  // Listed by kind, and counted on /metrics by class and kind.
  client::ListOptions list;
  list.kind = v1::JOB_KIND_CHANGES;
  auto listed = c->ListJobs(list);
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(listed->jobs_size(), 1);
  httplib::Client http("127.0.0.1", RestPort());
  const std::string metrics = http.Get("/metrics")->body;
  EXPECT_EQ(Sample(metrics, "sgalign_changes_objects_total{class=\"moved\"}"), 1);
  EXPECT_EQ(Sample(metrics, "sgalign_changes_objects_total{class=\"unchanged\"}"), 4);
  EXPECT_EQ(Sample(metrics, "sgalign_jobs_submitted_total{kind=\"changes\"}"), 1);
}

TEST_F(ChangesE2eTest, TheSynchronousCallAndTheRestRouteGiveTheSameAnswer) {
  auto c = Client();
  v1::ChangesJob job =
      ChangesSpec(SceneInline(room_.reference), SceneInline(room_.rescan)).changes();
  auto sync = c->DetectChanges(job, std::chrono::seconds(120));
  ASSERT_TRUE(sync.ok()) << sync.status().ToString();
  ExpectTheKnownChanges(*sync);

  httplib::Client http("127.0.0.1", RestPort());
  http.set_read_timeout(120, 0);
  auto posted = http.Post("/v1/changes?timeout=120s", Json(job), "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 200) << posted->body.substr(0, 500);
  ExpectTheKnownChanges(FromJson<v1::ChangesResult>(posted->body));
}

TEST_F(ChangesE2eTest, BadInputIsRefusedWithAClearErrorAndNothingIsQueued) {
  auto c = Client();
  const std::string missing = "sha256:" + std::string(64, 'a');
  auto unknown = c->Submit(ChangesSpec(SceneInline(room_.reference), SceneByRef(missing)));
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), StatusCode::kNotFound);
  EXPECT_NE(unknown.status().message().find("spec.changes.rescan"), std::string::npos)
      << unknown.status().message();

  SceneGraph empty;
  empty.scene_id = "empty";
  auto no_objects = c->Submit(ChangesSpec(SceneInline(empty), SceneInline(room_.rescan)));
  ASSERT_FALSE(no_objects.ok());
  EXPECT_EQ(no_objects.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(no_objects.status().message().find("spec.changes.reference"), std::string::npos)
      << no_objects.status().message();

  v1::ChangeDetectionOptions bad;
  bad.set_moved_min_agreement(1.5F);
  auto out_of_range =
      c->Submit(ChangesSpec(SceneInline(room_.reference), SceneInline(room_.rescan), bad));
  ASSERT_FALSE(out_of_range.ok());
  EXPECT_EQ(out_of_range.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(out_of_range.status().message().find("moved_min_agreement"), std::string::npos)
      << out_of_range.status().message();

  auto listed = c->ListJobs({});
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(listed->jobs_size(), 0);
}

}  // namespace
}  // namespace sgalign::service

// The worker loop over the embedded backend, with the label-matching test pipeline.
#include "service/worker/worker_loop.h"

#include <thread>

#include <gtest/gtest.h>
#include <prometheus/registry.h>

#include "service/api/alignment_api.h"
#include "service/api/scene_codec.h"
#include "tests/service/label_matching_pipeline.h"
#include "tests/service/test_scenes.h"

namespace sgalign::service {
namespace {

using std::chrono::milliseconds;
using testing::LabelMatchingPipeline;
using testing::MakeScene;

class WorkerLoopTest : public ::testing::Test {
 protected:
  WorkerLoopTest()
      : backend_(NewEmbeddedBackend()), metrics_(registry_), api_(backend_, &metrics_, {}) {}

  WorkerOptions Options(int parallel = 2) {
    WorkerOptions o;
    o.worker_id = "test-worker";
    o.parallel_tasks = parallel;
    o.dequeue_wait = milliseconds(20);
    o.monitor_interval = milliseconds(10);
    o.retry_backoff = milliseconds(1);
    o.drain_timeout = milliseconds(5000);
    return o;
  }

  v1::SceneInput Inline(const SceneGraph& scene) {
    v1::SceneInput input;
    SceneToProto(scene, input.mutable_scene());
    return input;
  }

  std::string SubmitAlign(std::optional<milliseconds> timeout = std::nullopt) {
    v1::SubmitJobRequest request;
    *request.mutable_spec()->mutable_align()->mutable_source() = Inline(MakeScene("src", 4));
    *request.mutable_spec()->mutable_align()->mutable_reference() =
        Inline(MakeScene("ref", 3, Eigen::Vector3f(1, 0, 0)));
    if (timeout)
      request.mutable_timeout()->set_nanos(static_cast<int>(timeout->count() * 1'000'000));
    auto job = api_.SubmitJob("default", request);
    EXPECT_TRUE(job.ok()) << job.status().ToString();
    return job.ok() ? job->job_id() : "";
  }

  // Waits (without a time limit the test asserts on) until the job is terminal.
  JobRecord AwaitTerminal(const std::string& id) {
    JobRecord r = *backend_.jobs->Get(id);
    while (!IsTerminal(r.state)) {
      r = *backend_.jobs->WaitForChange(id, r.version, std::chrono::seconds(60));
    }
    return r;
  }

  ServiceBackend backend_;
  prometheus::Registry registry_;
  ServiceMetrics metrics_;
  AlignmentApi api_;
  LabelMatchingPipeline pipeline_;
};

TEST_F(WorkerLoopTest, AlignJobSucceedsWithTheMatchesOfThePipeline) {
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options());
  ASSERT_TRUE(loop.Start().ok());
  const JobRecord done = AwaitTerminal(SubmitAlign());
  ASSERT_EQ(done.state, JobState::kSucceeded) << done.error.ToString();
  EXPECT_EQ(done.attempts, 1);
  v1::JobResult result;
  ASSERT_TRUE(result.ParseFromString(done.result));
  ASSERT_EQ(result.align().matches_size(), 4);
  EXPECT_EQ(result.align().matches(0).src_id(), 1);
  EXPECT_EQ(result.align().matches(0).candidates(0).ref_id(), 1);  // chair -> chair
  EXPECT_FLOAT_EQ(result.align().alignment_score(), 1.F);
  loop.Stop();  // lets the task finish its ack
  EXPECT_EQ(backend_.queue->Stats()->depth(), 0);
}

TEST_F(WorkerLoopTest, MosaicOf200ScenesFansOutAndPlacesEveryScene) {
  v1::SubmitJobRequest request;
  // The paper's protocol: every scene registered to the origin, 199 pair tasks.
  request.mutable_spec()->mutable_mosaic()->mutable_options()->set_method(
      v1::MOSAIC_METHOD_TO_ORIGIN);
  std::vector<std::string> refs;
  for (int i = 0; i < 200; ++i) {
    SceneGraph scene =
        MakeScene("part-" + std::to_string(i), 3, Eigen::Vector3f(static_cast<float>(i), 0, 0), 4);
    v1::UploadSceneRequest upload;
    SceneToProto(scene, upload.mutable_scene());
    auto uploaded = api_.UploadScene("default", upload);
    ASSERT_TRUE(uploaded.ok());
    refs.push_back(uploaded->scene_ref());
    request.mutable_spec()->mutable_mosaic()->add_scenes()->set_scene_ref(uploaded->scene_ref());
  }
  auto job = api_.SubmitJob("default", request);
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(4));
  ASSERT_TRUE(loop.Start().ok());
  const JobRecord done = AwaitTerminal(job->job_id());
  ASSERT_EQ(done.state, JobState::kSucceeded) << done.error.ToString();
  EXPECT_EQ(done.progress.total, 199);
  EXPECT_EQ(done.progress.done, 199);
  v1::JobResult result;
  ASSERT_TRUE(result.ParseFromString(done.result));
  const v1::MosaicResult& mosaic = result.mosaic();
  ASSERT_EQ(mosaic.poses_size(), 200);
  EXPECT_EQ(mosaic.unplaced_size(), 0);
  EXPECT_EQ(mosaic.edges_size(), 199);
  // Scene 17 sits 17 m along x from the origin scene: its pose moves it back by 17 m.
  EXPECT_TRUE(mosaic.poses(17).placed());
  EXPECT_NEAR(mosaic.poses(17).pose().m(3), -17.F, 1e-4);
  EXPECT_EQ(mosaic.poses(17).scene_ref(), refs[17]);
  loop.Stop();
  EXPECT_EQ(backend_.queue->Stats()->depth(), 0);  // every pair and the combine acked
}

TEST_F(WorkerLoopTest, RetryableFailureIsRetriedAndTheJobSucceeds) {
  pipeline_.FailNext(1, Status(StatusCode::kUnavailable, "model busy"));
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(1));
  ASSERT_TRUE(loop.Start().ok());
  const JobRecord done = AwaitTerminal(SubmitAlign());
  EXPECT_EQ(done.state, JobState::kSucceeded);
  EXPECT_EQ(done.attempts, 2);
}

TEST_F(WorkerLoopTest, BadRequestFailureFailsTheJobWithItsCode) {
  pipeline_.FailNext(1, InvalidArgument("scene has fewer than 2 usable objects"));
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(1));
  ASSERT_TRUE(loop.Start().ok());
  const JobRecord done = AwaitTerminal(SubmitAlign());
  EXPECT_EQ(done.state, JobState::kFailed);
  EXPECT_EQ(done.error.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(done.error.message().find("fewer than 2"), std::string::npos);
  loop.Stop();
  EXPECT_EQ(backend_.queue->Stats()->depth(), 0);
}

TEST_F(WorkerLoopTest, BoundedRetriesEndInFailureAndADeadLetter) {
  pipeline_.FailNext(1000, Status(StatusCode::kUnavailable, "always busy"));
  WorkerOptions options = Options(1);
  options.max_deliveries = 3;
  WorkerLoop loop(backend_, pipeline_, &metrics_, options);
  ASSERT_TRUE(loop.Start().ok());
  const JobRecord done = AwaitTerminal(SubmitAlign());
  EXPECT_EQ(done.state, JobState::kFailed);
  EXPECT_EQ(done.error.code(), StatusCode::kAborted);
  EXPECT_EQ(done.attempts, 3);
  loop.Stop();
  auto stats = backend_.queue->Stats();
  EXPECT_EQ(stats->depth(), 0);
  EXPECT_EQ(stats->dead_lettered, 1);
}

TEST_F(WorkerLoopTest, CancelledJobIsNeverRun) {
  const std::string id = SubmitAlign();
  v1::CancelJobRequest cancel;
  cancel.set_job_id(id);
  ASSERT_TRUE(api_.CancelJob("default", cancel).ok());
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(1));
  ASSERT_TRUE(loop.Start().ok());
  while (backend_.queue->Stats()->depth() > 0) std::this_thread::sleep_for(milliseconds(5));
  loop.Stop();
  EXPECT_EQ(pipeline_.calls(), 0);
  EXPECT_EQ(backend_.jobs->Get(id)->state, JobState::kCancelled);
}

TEST_F(WorkerLoopTest, JobPastItsDeadlineFailsWithDeadlineExceeded) {
  const std::string id = SubmitAlign(milliseconds(1));
  std::this_thread::sleep_for(milliseconds(5));
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(1));
  ASSERT_TRUE(loop.Start().ok());
  const JobRecord done = AwaitTerminal(id);
  EXPECT_EQ(done.state, JobState::kFailed);
  EXPECT_EQ(done.error.code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(pipeline_.calls(), 0);
}

TEST_F(WorkerLoopTest, StopHandsBackATaskThatOutlastsTheDrainAndAnotherWorkerFinishesIt) {
  pipeline_.Close();
  WorkerOptions options = Options(1);
  options.drain_timeout = milliseconds(20);
  auto first = std::make_unique<WorkerLoop>(backend_, pipeline_, &metrics_, options);
  ASSERT_TRUE(first->Start().ok());
  const std::string id = SubmitAlign();
  while (pipeline_.waiting() == 0) std::this_thread::sleep_for(milliseconds(2));
  std::thread stopper([&] { first->Stop(); });
  // Handed back: the job is queued again and its task deliverable again.
  while (backend_.jobs->Get(id)->state != JobState::kQueued) {
    std::this_thread::sleep_for(milliseconds(2));
  }
  EXPECT_EQ(backend_.queue->Stats()->ready, 1);
  pipeline_.Open();
  stopper.join();
  WorkerLoop second(backend_, pipeline_, &metrics_, options);
  ASSERT_TRUE(second.Start().ok());
  const JobRecord done = AwaitTerminal(id);
  EXPECT_EQ(done.state, JobState::kSucceeded);
  EXPECT_EQ(done.attempts, 2);
}

TEST_F(WorkerLoopTest, PipelineExceptionFailsThatJobWithInternalAndTheWorkerGoesOn) {
  pipeline_.ThrowNext(1, "scripted pipeline exception");
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(1));
  ASSERT_TRUE(loop.Start().ok());
  const JobRecord thrown = AwaitTerminal(SubmitAlign());
  EXPECT_EQ(thrown.state, JobState::kFailed);
  EXPECT_EQ(thrown.error.code(), StatusCode::kInternal);
  EXPECT_NE(thrown.error.message().find("scripted pipeline exception"), std::string::npos)
      << thrown.error.ToString();
  EXPECT_EQ(thrown.attempts, 1);  // failed, not retried
  const JobRecord next = AwaitTerminal(SubmitAlign());
  EXPECT_EQ(next.state, JobState::kSucceeded) << next.error.ToString();
  loop.Stop();
  EXPECT_EQ(backend_.queue->Stats()->depth(), 0);
}

TEST_F(WorkerLoopTest, TaskPastTheServerRuntimeLimitFailsAndItsSlotIsFreed) {
  WorkerOptions options = Options(1);  // one slot: the second job runs only if it is freed
  options.runtime_limits.align = milliseconds(200);
  WorkerLoop loop(backend_, pipeline_, &metrics_, options);
  ASSERT_TRUE(loop.Start().ok());
  pipeline_.HoldNext(1);  // the first call never returns until Open()
  const auto start = std::chrono::steady_clock::now();
  const std::string stuck = SubmitAlign();  // submitted without a timeout
  const JobRecord overrun = AwaitTerminal(stuck);
  EXPECT_EQ(overrun.state, JobState::kFailed);
  EXPECT_EQ(overrun.error.code(), StatusCode::kDeadlineExceeded);
  EXPECT_NE(overrun.error.message().find("server's limit"), std::string::npos)
      << overrun.error.ToString();
  EXPECT_GE(std::chrono::steady_clock::now() - start, milliseconds(200));
  EXPECT_EQ(pipeline_.waiting(), 1);  // its call is still running
  const JobRecord next = AwaitTerminal(SubmitAlign());
  EXPECT_EQ(next.state, JobState::kSucceeded) << next.error.ToString();
  EXPECT_EQ(loop.tasks_overrun(), 1);
  pipeline_.Open();  // the late result is discarded
  loop.Stop();
  EXPECT_EQ(backend_.jobs->Get(stuck)->state, JobState::kFailed);
  EXPECT_EQ(backend_.queue->Stats()->depth(), 0);
}

TEST_F(WorkerLoopTest, RunningTaskPastItsJobDeadlineFailsAtOnceAndFreesItsSlot) {
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(1));
  ASSERT_TRUE(loop.Start().ok());
  pipeline_.HoldNext(1);
  const std::string stuck = SubmitAlign(milliseconds(300));
  const JobRecord overrun = AwaitTerminal(stuck);
  EXPECT_EQ(overrun.state, JobState::kFailed);
  EXPECT_EQ(overrun.error.code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(pipeline_.waiting(), 1);
  EXPECT_EQ(AwaitTerminal(SubmitAlign()).state, JobState::kSucceeded);
  pipeline_.Open();
  loop.Stop();
  EXPECT_EQ(backend_.queue->Stats()->depth(), 0);
}

TEST_F(WorkerLoopTest, CorruptTaskPayloadIsDeadLettered) {
  ASSERT_TRUE(backend_.queue->Enqueue("job-x", "\xff\xfe not a task").ok());
  WorkerLoop loop(backend_, pipeline_, &metrics_, Options(1));
  ASSERT_TRUE(loop.Start().ok());
  while (backend_.queue->Stats()->dead_lettered == 0) std::this_thread::sleep_for(milliseconds(5));
  loop.Stop();
  EXPECT_EQ(backend_.queue->Stats()->depth(), 0);
  EXPECT_EQ(pipeline_.calls(), 0);
}

}  // namespace
}  // namespace sgalign::service

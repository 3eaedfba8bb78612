// The service end to end over Redis: the front end's AlignmentApi in this process, jobs run by
// separate worker processes, everything shared through a real redis-server.
#include <chrono>
#include <set>

#include <gtest/gtest.h>

#include "tests/service/redis/redis_service_harness.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::testing {
namespace {

using service::JobRecord;
using service::JobState;

TEST_F(RedisServiceTest, AlignJobIsRunByAWorkerProcess) {
  ChildProcess worker = StartWorker({.worker_id = "worker-a"});
  const std::string job = Submit(AlignRequest({"chair", "table"}));
  const JobRecord done = WaitUntilTerminal(job);
  ASSERT_EQ(done.state, JobState::kSucceeded) << done.error.ToString();
  EXPECT_EQ(done.attempts, 1);
  EXPECT_EQ(done.worker_id, "worker-a");
  v1::JobResult result;
  ASSERT_TRUE(result.ParseFromString(done.result));
  ASSERT_EQ(result.align().matches_size(), 2);
  EXPECT_EQ(result.align().matches(1).src_id(), 2);
  EXPECT_EQ(result.align().matches(1).candidates(0).ref_id(), 2);
  EXPECT_EQ(AlignResultPid(done), worker.pid());

  v1::GetJobRequest get;
  get.set_job_id(job);
  auto api_view = api_->GetJob("default", get);
  ASSERT_TRUE(api_view.ok());
  EXPECT_EQ(api_view->state(), v1::JOB_STATE_SUCCEEDED);
}

TEST_F(RedisServiceTest, MosaicBatchFansOutOverTwoWorkerProcesses) {
  ChildProcess first = StartWorker({.worker_id = "worker-a"});
  ChildProcess second = StartWorker({.worker_id = "worker-b"});
  constexpr int kScenes = 16;
  v1::SubmitJobRequest request;
  for (int i = 0; i < kScenes; ++i) {
    *request.mutable_spec()->mutable_mosaic()->add_scenes()->mutable_scene() =
        MakeScene("scan-" + std::to_string(i), {"chair", "table", "wall"});
  }
  // The scripted registrations carry no object pairs: strong edges only without the evidence
  // bar (PoseGraphOptions.min_consistent_pairs; mosaic_test.cpp tests it).
  request.mutable_spec()
      ->mutable_mosaic()
      ->mutable_options()
      ->mutable_pose_graph()
      ->set_min_consistent_pairs(0);
  const JobRecord done = WaitUntilTerminal(Submit(request));
  ASSERT_EQ(done.state, JobState::kSucceeded) << done.error.ToString();
  // The default, global: the scripted screening keeps (i, i + 1) and (i, i + 2), 2 N - 3 pairs
  // registered as pair tasks, and the pose graph places every scene through them.
  constexpr int kPairs = 2 * kScenes - 3;
  EXPECT_EQ(done.progress.total, kPairs);
  EXPECT_EQ(done.progress.done, kPairs);
  v1::JobResult result;
  ASSERT_TRUE(result.ParseFromString(done.result));
  ASSERT_EQ(result.mosaic().poses_size(), kScenes);
  EXPECT_EQ(result.mosaic().method(), v1::MOSAIC_METHOD_GLOBAL);
  EXPECT_EQ(result.mosaic().screened_pairs(), kScenes * (kScenes - 1) / 2);
  EXPECT_EQ(result.mosaic().candidate_pairs(), kPairs);
  for (const auto& pose : result.mosaic().poses()) EXPECT_TRUE(pose.placed());
  EXPECT_EQ(result.mosaic().edges_size(), kPairs);
  std::set<int> pids;
  for (const auto& edge : result.mosaic().edges()) {
    pids.insert(static_cast<int>(edge.registration().elapsed_ms()));
  }
  for (int pid : pids) EXPECT_TRUE(pid == first.pid() || pid == second.pid()) << pid;
}

TEST_F(RedisServiceTest, CancelledRunningJobEndsCancelledAndLeavesTheQueue) {
  ChildProcess worker = StartWorker({.worker_id = "worker-a"});
  const std::string job = Submit(AlignRequest({"slow"}));
  WaitUntil(job, [](const JobRecord& r) { return r.state == JobState::kRunning; });
  v1::CancelJobRequest cancel;
  cancel.set_job_id(job);
  auto cancelled = api_->CancelJob("default", cancel);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status().ToString();
  const JobRecord done = WaitUntilTerminal(job);
  EXPECT_EQ(done.state, JobState::kCancelled);
  EXPECT_EQ(done.error.code(), StatusCode::kCancelled);
  // The worker notices, discards its result and acks: the queue empties.
  EXPECT_EQ(WaitUntilQueueIsEmpty().depth(), 0);
  auto after = backend_->jobs->Get(job);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->state, JobState::kCancelled);
}

TEST_F(RedisServiceTest, SubmitWithAnIdempotencyKeyRunsTheJobOnce) {
  v1::SubmitJobRequest request = AlignRequest({"chair"});
  request.set_idempotency_key("client-retry-7");
  const std::string first = Submit(request);
  const std::string again = Submit(request);
  EXPECT_EQ(first, again);
  ChildProcess worker = StartWorker({.worker_id = "worker-a"});
  EXPECT_EQ(WaitUntilTerminal(first).state, JobState::kSucceeded);
  EXPECT_EQ(WaitUntilQueueIsEmpty().depth(), 0);
  auto count = backend_->jobs->Count();
  ASSERT_TRUE(count.ok());
  EXPECT_EQ(*count, 1);
}

TEST_F(RedisServiceTest, WorkerExportsPrometheusMetricsAndProbes) {
  auto port = FindFreeLoopbackPort();
  ASSERT_TRUE(port.ok());
  ChildProcess worker =
      StartWorker({.worker_id = "worker-a", .metrics_listen = fmt::format("127.0.0.1:{}", *port)});
  EXPECT_EQ(WaitUntilTerminal(Submit(AlignRequest({"chair"}))).state, JobState::kSucceeded);

  // The worker ran a job, so its exporter is up.
  httplib::Client client("127.0.0.1", *port);
  auto response = client.Get("/metrics");
  ASSERT_TRUE(response) << httplib::to_string(response.error());
  EXPECT_EQ(response->status, 200);
  EXPECT_NE(response->body.find("sgalign_workers 2"), std::string::npos) << response->body;
  EXPECT_NE(response->body.find("sgalign_queue_depth 0"), std::string::npos);
  EXPECT_NE(response->body.find("sgalign_jobs_completed_total{"), std::string::npos);
  // The probes a deployment uses: alive, and ready (it takes tasks and Redis answers).
  auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  auto ready = client.Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
}

TEST_F(RedisServiceTest, WorkerWithAMalformedRedisUrlExitsWithAClearError) {
  auto child = ChildProcess::Spawn({SGALIGN_SCRIPTED_WORKER_BINARY, "--redis", "http://nope"},
                                   logs_->path() / "bad.log");
  ASSERT_TRUE(child.ok());
  EXPECT_EQ(child->Wait(std::chrono::seconds(30)), 2);
  EXPECT_NE(WorkerLog("bad").find("expected redis://"), std::string::npos);
}

}  // namespace
}  // namespace sgalign::testing

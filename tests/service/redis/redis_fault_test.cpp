// Fault tests of the service over Redis: worker processes killed, hung and crashing, Redis
// restarted, the queue full. Each test runs a real redis-server and real worker processes.
#include <signal.h>

#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "tests/service/redis/redis_service_harness.h"

namespace sgalign::testing {
namespace {

using service::JobRecord;
using service::JobState;
using std::chrono::milliseconds;

bool IsRunning(const JobRecord& record) { return record.state == JobState::kRunning; }

TEST_F(RedisServiceTest, JobOfAWorkerKilledMidJobIsCompletedByAnotherWorkerExactlyOnce) {
  ChildProcess doomed = StartWorker({.worker_id = "worker-doomed"});
  const std::string job = Submit(AlignRequest({"slow", "chair"}));
  const JobRecord running = WaitUntil(job, IsRunning);
  EXPECT_EQ(running.worker_id, "worker-doomed");
  doomed.Kill();  // SIGKILL in the middle of the 3 s pipeline call

  ChildProcess rescuer = StartWorker({.worker_id = "worker-rescuer"});
  const JobRecord done = WaitUntilTerminal(job);
  EXPECT_EQ(done.state, JobState::kSucceeded) << done.error.ToString();
  EXPECT_EQ(done.attempts, 2);
  EXPECT_EQ(done.worker_id, "worker-rescuer");
  EXPECT_EQ(AlignResultPid(done), rescuer.pid());

  const service::QueueStats stats = WaitUntilQueueIsEmpty();
  EXPECT_EQ(stats.depth(), 0);
  EXPECT_EQ(stats.dead_lettered, 0);
}

TEST_F(RedisServiceTest, HungWorkerWakingUpLateDoesNotOverwriteTheStoredResult) {
  ChildProcess hung = StartWorker({.worker_id = "worker-hung"});
  const std::string job = Submit(AlignRequest({"slow", "chair"}));
  WaitUntil(job, IsRunning);
  ASSERT_EQ(kill(hung.pid(), SIGSTOP), 0);  // hangs: no heartbeat, no progress

  ChildProcess rescuer = StartWorker({.worker_id = "worker-rescuer"});
  const JobRecord done = WaitUntilTerminal(job);
  ASSERT_EQ(done.state, JobState::kSucceeded);
  EXPECT_EQ(AlignResultPid(done), rescuer.pid());

  // The hung worker resumes, finishes its pipeline call and tries to store its result; then it
  // drains and exits on SIGTERM.
  ASSERT_EQ(kill(hung.pid(), SIGCONT), 0);
  EXPECT_EQ(hung.Stop(SIGTERM, std::chrono::seconds(30)), 0);

  auto after = backend_->jobs->Get(job);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->version, done.version);
  EXPECT_EQ(after->end_time, done.end_time);
  EXPECT_EQ(AlignResultPid(*after), rescuer.pid());
  EXPECT_EQ(WaitUntilQueueIsEmpty().depth(), 0);
}

TEST_F(RedisServiceTest, SigtermHandsARunningJobBackForAnotherWorker) {
  ChildProcess leaving = StartWorker({.worker_id = "worker-leaving", .drain_timeout_s = 1});
  const std::string job = Submit(AlignRequest({"slow", "chair"}));
  WaitUntil(job, IsRunning);
  ChildProcess staying = StartWorker({.worker_id = "worker-staying"});
  // Drain: the 3 s job does not finish within 1 s, so it is handed back, not left to time out.
  EXPECT_EQ(leaving.Stop(SIGTERM, std::chrono::seconds(30)), 0);

  const JobRecord done = WaitUntilTerminal(job);
  EXPECT_EQ(done.state, JobState::kSucceeded);
  EXPECT_EQ(done.worker_id, "worker-staying");
  EXPECT_EQ(AlignResultPid(done), staying.pid());
  EXPECT_NE(WorkerLog("worker-leaving").find("handed job"), std::string::npos);
}

TEST_F(RedisServiceTest, RepeatedlyFailingJobLandsInTheDeadLetterStreamAfterTheRetryBound) {
  ChildProcess worker = StartWorker({.worker_id = "worker-a", .max_deliveries = 3});
  const std::string job = Submit(AlignRequest({"unavailable", "chair"}));
  const JobRecord failed = WaitUntilTerminal(job);
  EXPECT_EQ(failed.state, JobState::kFailed);
  EXPECT_EQ(failed.error.code(), StatusCode::kAborted);
  EXPECT_EQ(failed.attempts, 3);

  const std::vector<service::DeadLetter> letters = WaitForDeadLetters(1);
  ASSERT_EQ(letters.size(), 1U);
  EXPECT_EQ(letters[0].message.job_id, job);
  EXPECT_EQ(letters[0].message.delivery_count, 4);
  EXPECT_EQ(letters[0].reason.code(), StatusCode::kAborted);
  EXPECT_EQ(WaitUntilQueueIsEmpty().depth(), 0);

  // The worker is still healthy: the next job succeeds.
  const JobRecord next = WaitUntilTerminal(Submit(AlignRequest({"chair"})));
  EXPECT_EQ(next.state, JobState::kSucceeded);
}

TEST_F(RedisServiceTest, JobThatCrashesEveryWorkerIsDeadLetteredAfterTheRetryBound) {
  const WorkerProcessOptions options{.worker_id = "worker-a", .max_deliveries = 2};
  ChildProcess worker = StartWorker(options);
  const std::string job = Submit(AlignRequest({"crash", "chair"}));
  // A supervisor (as Kubernetes would) restarts the worker each time the job kills it.
  int restarts = 0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  StatusOr<JobRecord> record = backend_->jobs->Get(job);
  while (record.ok() && !service::IsTerminal(record->state) &&
         std::chrono::steady_clock::now() < give_up) {
    int code = 0;
    if (worker.HasExited(&code)) {
      EXPECT_EQ(code, 128 + SIGKILL);
      worker = StartWorker(options);
      ++restarts;
    }
    std::this_thread::sleep_for(milliseconds(50));
    record = backend_->jobs->Get(job);
  }
  ASSERT_TRUE(record.ok()) << record.status().ToString();
  EXPECT_EQ(record->state, JobState::kFailed);
  EXPECT_EQ(record->error.code(), StatusCode::kAborted);
  EXPECT_EQ(restarts, 2);  // deliveries 1 and 2 crashed; the 3rd is over the bound
  const std::vector<service::DeadLetter> letters = WaitForDeadLetters(1);
  ASSERT_EQ(letters.size(), 1U);
  EXPECT_EQ(letters[0].message.job_id, job);
}

class RedisDurabilityTest : public RedisServiceTest {
 protected:
  RedisServerOptions ServerOptions() const override {
    RedisServerOptions options;
    options.appendfsync = "always";
    return options;
  }
};

TEST_F(RedisDurabilityTest, QueuedJobsSurviveARedisCrashAndRestart) {
  std::set<std::string> jobs;
  for (int i = 0; i < 12; ++i) jobs.insert(Submit(AlignRequest({"chair"}, std::to_string(i))));
  ASSERT_EQ(jobs.size(), 12U);
  ASSERT_TRUE(server_->Kill().ok());  // SIGKILL: no shutdown flush
  ASSERT_TRUE(server_->StartAgain().ok());

  ChildProcess first = StartWorker({.worker_id = "worker-a"});
  ChildProcess second = StartWorker({.worker_id = "worker-b"});
  for (const std::string& job : jobs) {
    const JobRecord done = WaitUntilTerminal(job);
    EXPECT_EQ(done.state, JobState::kSucceeded) << job << ": " << done.error.ToString();
    EXPECT_EQ(done.attempts, 1) << job;
  }
  const service::QueueStats stats = WaitUntilQueueIsEmpty();
  EXPECT_EQ(stats.depth(), 0);
  EXPECT_EQ(stats.dead_lettered, 0);
}

TEST_F(RedisServiceTest, JobsInFlightSurviveARedisRestartWhileWorkersRun) {
  ChildProcess first = StartWorker({.worker_id = "worker-a", .slow_ms = 300});
  ChildProcess second = StartWorker({.worker_id = "worker-b", .slow_ms = 300});
  std::vector<std::string> jobs;
  for (int i = 0; i < 16; ++i) jobs.push_back(Submit(AlignRequest({"slow"}, std::to_string(i))));
  WaitUntilTerminal(jobs.front());
  ASSERT_TRUE(server_->Restart().ok());  // SIGTERM: Redis flushes its AOF and exits

  for (const std::string& job : jobs) {
    const JobRecord done = WaitUntilTerminal(job);
    EXPECT_EQ(done.state, JobState::kSucceeded) << job << ": " << done.error.ToString();
  }
  const service::QueueStats stats = WaitUntilQueueIsEmpty();
  EXPECT_EQ(stats.depth(), 0);
  EXPECT_EQ(stats.dead_lettered, 0);
  EXPECT_EQ(first.HasExited(), false);
  EXPECT_EQ(second.HasExited(), false);
}

class RedisFullQueueTest : public RedisServiceTest {
 protected:
  redis::RedisBackendOptions FrontEndOptions() const override {
    redis::RedisBackendOptions options = RedisServiceTest::FrontEndOptions();
    options.queue.max_depth = 4;
    return options;
  }
};

TEST_F(RedisFullQueueTest, FullQueueAnswersResourceExhaustedAndRunsEveryAcceptedJob) {
  std::vector<std::string> accepted;
  int refused = 0;
  for (int i = 0; i < 7; ++i) {
    auto job = api_->SubmitJob("default", AlignRequest({"chair"}, std::to_string(i)));
    if (job.ok()) {
      accepted.push_back(job->job_id());
    } else {
      EXPECT_EQ(job.status().code(), StatusCode::kResourceExhausted) << job.status().ToString();
      ++refused;
    }
  }
  EXPECT_EQ(accepted.size(), 4U);
  EXPECT_EQ(refused, 3);
  auto count = backend_->jobs->Count();
  ASSERT_TRUE(count.ok());
  EXPECT_EQ(*count, 4);  // a refused submit leaves no record behind

  ChildProcess worker = StartWorker({.worker_id = "worker-a"});
  for (const std::string& job : accepted) {
    EXPECT_EQ(WaitUntilTerminal(job).state, JobState::kSucceeded) << job;
  }
  // Room again once the accepted jobs ran.
  EXPECT_TRUE(api_->SubmitJob("default", AlignRequest({"chair"}, "later")).ok());
}

}  // namespace
}  // namespace sgalign::testing

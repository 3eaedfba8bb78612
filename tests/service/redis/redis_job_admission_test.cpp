// The Redis JobAdmission against a real redis-server: the record, its idempotency key and its
// first task are written by one script (all or nothing), Redis out of memory is
// RESOURCE_EXHAUSTED, and the orphan sweep gives a QUEUED record without a task a new one.
#include "service/redis/redis_job_admission.h"

#include <atomic>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "service/redis/redis_backend.h"
#include "service/redis/redis_keys.h"
#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::redis {
namespace {

using service::JobKind;
using service::JobRecord;
using service::JobState;
using service::ServiceBackend;

JobRecord AlignRequest(const std::string& key = "") {
  JobRecord r;
  r.kind = JobKind::kAlign;
  r.request = "spec";
  r.request_digest = "digest";
  r.idempotency_key = key;
  return r;
}

JobRecord MosaicRequest() {
  JobRecord r = AlignRequest();
  r.kind = JobKind::kMosaic;
  return r;
}

std::string TaskOf(const std::string& job_id) { return "task-of-" + job_id; }

class RedisJobAdmissionTest : public sgalign::testing::RedisServerTest {
 protected:
  ServiceBackend& Backend(std::int64_t max_depth,
                          std::optional<std::int64_t> max_priority_depth = std::nullopt) {
    RedisBackendOptions options;
    options.redis = server_->Config();
    options.queue.max_depth = max_depth;
    options.queue.max_priority_depth = max_priority_depth;
    options.queue.block_slice = std::chrono::milliseconds(50);
    auto backend = CreateRedisBackend(options);
    EXPECT_TRUE(backend.ok()) << backend.status().ToString();
    backend_ = std::make_unique<ServiceBackend>(std::move(backend).value());
    return *backend_;
  }

  std::string TakeAndAck() {
    auto m = backend_->queue->Dequeue("test-worker", std::chrono::milliseconds(500));
    EXPECT_TRUE(m.ok() && m->has_value());
    if (!m.ok() || !m->has_value()) return "";
    EXPECT_TRUE(backend_->queue->Ack(**m).ok());
    return (*m)->payload;
  }

  StatusOr<RedisReply> Call(const std::vector<std::string>& args) {
    RedisConnectionPool pool(server_->Config());
    auto lease = pool.Acquire();
    return lease->Call(args);
  }

  void TearDown() override {
    backend_.reset();
    RedisServerTest::TearDown();
  }

  std::unique_ptr<ServiceBackend> backend_;
};

TEST_F(RedisJobAdmissionTest, AdmittedJobHasItsTaskInTheStream) {
  ServiceBackend& b = Backend(10);
  auto admitted = b.admission->Admit(AlignRequest(), TaskOf);
  ASSERT_TRUE(admitted.ok()) << admitted.status().ToString();
  EXPECT_TRUE(admitted->created);
  EXPECT_EQ(admitted->record.state, JobState::kQueued);
  EXPECT_EQ(b.queue->Stats()->depth(), 1);
  EXPECT_EQ(TakeAndAck(), "task-of-" + admitted->record.job_id);
}

// A worker may take the task the moment the admission script ends; the submit's answer is still
// the job as it was accepted (QUEUED, version 1), as the API promises, never a later state.
TEST_F(RedisJobAdmissionTest, TheAnswerIsTheJobAsAdmittedEvenWhenAWorkerStartsItAtOnce) {
  ServiceBackend& b = Backend(1000);
  std::atomic<bool> stop{false};
  std::atomic<int> started{0};
  std::thread worker([&] {
    while (!stop.load()) {
      auto m = b.queue->Dequeue("eager-worker", std::chrono::milliseconds(20));
      if (!m.ok() || !m->has_value()) continue;
      const std::string job_id = (*m)->payload.substr(std::string("task-of-").size());
      if (b.jobs->MarkRunning(job_id, "eager-worker").ok()) ++started;
      (void)b.queue->Ack(**m);
    }
  });
  for (int i = 0; i < 60; ++i) {
    auto admitted = b.admission->Admit(AlignRequest(), TaskOf);
    ASSERT_TRUE(admitted.ok()) << admitted.status().ToString();
    EXPECT_EQ(admitted->record.state, JobState::kQueued) << i;
    EXPECT_EQ(admitted->record.version, 1U) << i;
    EXPECT_TRUE(admitted->record.worker_id.empty()) << i;
  }
  // The worker took the tasks while the admissions went on (and takes the rest now).
  for (int i = 0; i < 500 && started.load() < 60; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stop = true;
  worker.join();
  EXPECT_EQ(started.load(), 60);
}

TEST_F(RedisJobAdmissionTest, AdmittedJobKeepsItsTenantAndItsKeyIsScopedToIt) {
  ServiceBackend& b = Backend(10);
  JobRecord acme = AlignRequest("shared-key");
  acme.tenant = "acme";
  JobRecord globex = AlignRequest("shared-key");
  globex.tenant = "globex";
  globex.request_digest = "another-digest";  // same key, other tenant: no conflict
  auto a = b.admission->Admit(acme, TaskOf);
  auto g = b.admission->Admit(globex, TaskOf);
  ASSERT_TRUE(a.ok() && g.ok()) << g.status().ToString();
  EXPECT_TRUE(g->created);
  EXPECT_NE(a->record.job_id, g->record.job_id);
  EXPECT_EQ(a->record.tenant, "acme");
  EXPECT_EQ(g->record.idempotency_key, "shared-key");
  EXPECT_EQ(b.jobs->GetOwned(g->record.job_id, "acme").status().code(), StatusCode::kNotFound);
  auto again = b.admission->Admit(acme, TaskOf);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->record.job_id, a->record.job_id);
  EXPECT_EQ(b.queue->Stats()->depth(), 2);
}

TEST_F(RedisJobAdmissionTest, FullQueueRefusesAndWritesNothing) {
  ServiceBackend& b = Backend(1);
  ASSERT_TRUE(b.admission->Admit(AlignRequest(), TaskOf).ok());
  auto refused = b.admission->Admit(AlignRequest("a-key"), TaskOf);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(*b.jobs->Count(), 1);
  EXPECT_EQ(b.queue->Stats()->depth(), 1);
  // The idempotency key was not written: after room frees up it makes a new, enqueued job.
  TakeAndAck();
  auto retried = b.admission->Admit(AlignRequest("a-key"), TaskOf);
  ASSERT_TRUE(retried.ok()) << retried.status().ToString();
  EXPECT_TRUE(retried->created);
  EXPECT_EQ(TakeAndAck(), "task-of-" + retried->record.job_id);
}

TEST_F(RedisJobAdmissionTest, AMosaicsFollowUpsPastTheDepthRefuseMosaicsButNotSmallJobs) {
  ServiceBackend& b = Backend(2);
  auto mosaic = b.admission->Admit(MosaicRequest(), TaskOf);
  ASSERT_TRUE(mosaic.ok()) << mosaic.status().ToString();
  service::EnqueueOptions follow_up;
  follow_up.lane = service::QueueLane::kBulk;
  follow_up.exempt_from_limit = true;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(b.queue->Enqueue(mosaic->record.job_id, fmt::format("pair-{}", i), follow_up).ok());
  }
  auto another = b.admission->Admit(MosaicRequest(), TaskOf);
  ASSERT_FALSE(another.ok());
  EXPECT_EQ(another.status().code(), StatusCode::kResourceExhausted);
  // Small jobs have their own lane and budget (max_depth here): both admitted, and taken first.
  auto align = b.admission->Admit(AlignRequest(), TaskOf);
  ASSERT_TRUE(align.ok()) << align.status().ToString();
  ASSERT_TRUE(b.admission->Admit(AlignRequest(), TaskOf).ok());
  EXPECT_EQ(b.admission->Admit(AlignRequest(), TaskOf).status().code(),
            StatusCode::kResourceExhausted);
  EXPECT_EQ(*b.jobs->Count(), 3);
  EXPECT_EQ(TakeAndAck(), "task-of-" + align->record.job_id);
}

TEST_F(RedisJobAdmissionTest, SmallJobsAreCheckedAgainstThePriorityBudget) {
  ServiceBackend& b = Backend(10, 1);
  ASSERT_TRUE(b.admission->Admit(AlignRequest(), TaskOf).ok());
  auto refused = b.admission->Admit(AlignRequest("a-key"), TaskOf);
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(refused.status().message().find("small-job"), std::string::npos)
      << refused.status().ToString();
  EXPECT_TRUE(b.admission->Admit(MosaicRequest(), TaskOf).ok());
}

TEST_F(RedisJobAdmissionTest, SweptOrphanGetsItsTaskInItsKindsLane) {
  ServiceBackend& b = Backend(10);
  auto orphan = b.jobs->Create(AlignRequest());
  ASSERT_TRUE(orphan.ok());
  auto swept = b.admission->SweepOrphans(std::chrono::milliseconds(0), TaskOf);
  ASSERT_TRUE(swept.ok()) << swept.status().ToString();
  ASSERT_EQ(swept->size(), 1U);
  auto length = Call({"XLEN", RedisKeys(server_->Config().key_prefix).PriorityQueue()});
  ASSERT_TRUE(length.ok());
  EXPECT_EQ(length->AsInteger(), 1);
}

TEST_F(RedisJobAdmissionTest, ConcurrentSubmitsOfOneKeyMakeOneJobAndOneTask) {
  ServiceBackend& b = Backend(100);
  std::vector<std::thread> threads;
  std::vector<std::string> ids(12);
  std::vector<int> created(12, 0);
  for (int i = 0; i < 12; ++i) {
    threads.emplace_back([&, i] {
      auto r = b.admission->Admit(AlignRequest("same-key"), TaskOf);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      ids[i] = r->record.job_id;
      created[i] = r->created ? 1 : 0;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), 1U);
  int total = 0;
  for (int c : created) total += c;
  EXPECT_EQ(total, 1);
  EXPECT_EQ(b.queue->Stats()->depth(), 1);
}

TEST_F(RedisJobAdmissionTest, RedisOutOfMemoryIsResourceExhausted) {
  ServiceBackend& b = Backend(10);
  ASSERT_TRUE(Call({"CONFIG", "SET", "maxmemory-policy", "noeviction"}).ok());
  ASSERT_TRUE(Call({"CONFIG", "SET", "maxmemory", "1"}).ok());
  auto refused = b.admission->Admit(AlignRequest(), TaskOf);
  ASSERT_TRUE(Call({"CONFIG", "SET", "maxmemory", "0"}).ok());
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted) << refused.status().ToString();
  EXPECT_EQ(*b.jobs->Count(), 0);
}

TEST_F(RedisJobAdmissionTest, SweepGivesAQueuedRecordWithoutATaskANewOne) {
  ServiceBackend& b = Backend(10);
  auto admitted = b.admission->Admit(AlignRequest(), TaskOf);
  ASSERT_TRUE(admitted.ok());
  // A record without a task: written by the store alone (a two-step writer that died between
  // the steps).
  auto orphan = b.jobs->Create(AlignRequest());
  ASSERT_TRUE(orphan.ok());
  const std::string id = orphan->record.job_id;

  auto early = b.admission->SweepOrphans(std::chrono::hours(1), TaskOf);
  ASSERT_TRUE(early.ok()) << early.status().ToString();
  EXPECT_TRUE(early->empty());

  auto swept = b.admission->SweepOrphans(std::chrono::milliseconds(0), TaskOf);
  ASSERT_TRUE(swept.ok()) << swept.status().ToString();
  EXPECT_EQ(*swept, std::vector<std::string>{id});
  EXPECT_EQ(b.queue->Stats()->depth(), 2);
  auto again = b.admission->SweepOrphans(std::chrono::milliseconds(0), TaskOf);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->empty()) << "a job with a live task is never enqueued twice";

  // Its task is taken and dropped without the job finishing (a lost message): swept again.
  std::set<std::string> payloads = {TakeAndAck(), TakeAndAck()};
  EXPECT_TRUE(payloads.contains("task-of-" + id));
  auto lost = b.admission->SweepOrphans(std::chrono::milliseconds(0), TaskOf);
  ASSERT_TRUE(lost.ok());
  EXPECT_EQ(lost->size(), 2U) << "both records are still QUEUED and neither has a task now";

  // A job that left QUEUED is never swept.
  ASSERT_TRUE(b.jobs->Cancel(id).ok());
  TakeAndAck();
  TakeAndAck();
  auto after_cancel = b.admission->SweepOrphans(std::chrono::milliseconds(0), TaskOf);
  ASSERT_TRUE(after_cancel.ok());
  EXPECT_EQ(*after_cancel, std::vector<std::string>{admitted->record.job_id});
}

}  // namespace
}  // namespace sgalign::redis

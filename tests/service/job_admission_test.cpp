// The embedded JobAdmission: a job's record and its first task exist together or not at all,
// an idempotency key never names a job that was refused, and the orphan sweep gives a QUEUED
// record without a task a new one.
#include "service/queue/job_admission.h"

#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "service/backend.h"

namespace sgalign::service {
namespace {

JobRecord AlignRequest(const std::string& key = "") {
  JobRecord r;
  r.kind = JobKind::kAlign;
  r.request = "spec";
  r.request_digest = "digest";
  r.idempotency_key = key;
  return r;
}

std::string TaskOf(const std::string& job_id) { return "task-of-" + job_id; }

ServiceBackend BackendWithDepth(std::int64_t max_depth) {
  EmbeddedQueueOptions queue;
  queue.max_depth = max_depth;
  return NewEmbeddedBackend(queue);
}

// Takes the next message and acks it (a worker that finished it). Returns its payload.
std::string TakeAndAck(JobQueue& queue) {
  auto m = queue.Dequeue("test-worker", std::chrono::milliseconds(100));
  EXPECT_TRUE(m.ok() && m->has_value());
  if (!m.ok() || !m->has_value()) return "";
  EXPECT_TRUE(queue.Ack(**m).ok());
  return (*m)->payload;
}

TEST(EmbeddedJobAdmission, AdmittedJobHasItsTaskInTheQueue) {
  ServiceBackend b = BackendWithDepth(10);
  auto admitted = b.admission->Admit(AlignRequest(), TaskOf);
  ASSERT_TRUE(admitted.ok()) << admitted.status().ToString();
  EXPECT_TRUE(admitted->created);
  EXPECT_EQ(admitted->record.state, JobState::kQueued);
  EXPECT_EQ(TakeAndAck(*b.queue), "task-of-" + admitted->record.job_id);
}

TEST(EmbeddedJobAdmission, FullQueueRefusesAndLeavesNoRecord) {
  ServiceBackend b = BackendWithDepth(1);
  ASSERT_TRUE(b.admission->Admit(AlignRequest(), TaskOf).ok());
  auto refused = b.admission->Admit(AlignRequest(), TaskOf);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(*b.jobs->Count(), 1);
  EXPECT_EQ(b.queue->Stats()->depth(), 1);
}

// A mosaic's pair tasks filling the depth (the load command's 200-scene mosaic against a depth
// of 100 refused every synchronous Align before lanes) leave small jobs their own budget.
TEST(EmbeddedJobAdmission, AMosaicsFollowUpsPastTheDepthRefuseMosaicsButNotSmallJobs) {
  ServiceBackend b = BackendWithDepth(5);
  EnqueueOptions follow_up;
  follow_up.exempt_from_limit = true;
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(b.queue->Enqueue("mosaic", "pair", follow_up).ok());
  JobRecord mosaic = AlignRequest();
  mosaic.kind = JobKind::kMosaic;
  auto refused = b.admission->Admit(mosaic, TaskOf);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  for (JobKind kind : {JobKind::kAlign, JobKind::kOverlap, JobKind::kRegister}) {
    JobRecord small = AlignRequest();
    small.kind = kind;
    auto admitted = b.admission->Admit(small, TaskOf);
    EXPECT_TRUE(admitted.ok()) << admitted.status().ToString();
  }
  // And the first small job is the next task delivered, ahead of the 20 pairs.
  EXPECT_EQ(TakeAndAck(*b.queue).rfind("task-of-job-", 0), 0U);
}

TEST(EmbeddedJobAdmission, IdempotencyKeyOfARefusedSubmitNamesNoJob) {
  ServiceBackend b = BackendWithDepth(1);
  ASSERT_TRUE(b.admission->Admit(AlignRequest(), TaskOf).ok());
  ASSERT_FALSE(b.admission->Admit(AlignRequest("retry-me"), TaskOf).ok());
  TakeAndAck(*b.queue);  // room again
  auto retried = b.admission->Admit(AlignRequest("retry-me"), TaskOf);
  ASSERT_TRUE(retried.ok()) << retried.status().ToString();
  EXPECT_TRUE(retried->created) << "the key named a job that was never enqueued";
  EXPECT_EQ(TakeAndAck(*b.queue), "task-of-" + retried->record.job_id);
}

TEST(EmbeddedJobAdmission, ConcurrentSubmitsOfOneKeyMakeOneJobAndOneTask) {
  ServiceBackend b = BackendWithDepth(100);
  std::vector<std::thread> threads;
  std::vector<std::string> ids(16);
  std::vector<int> created(16, 0);
  for (int i = 0; i < 16; ++i) {
    threads.emplace_back([&, i] {
      auto r = b.admission->Admit(AlignRequest("same-key"), TaskOf);
      ASSERT_TRUE(r.ok());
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

TEST(EmbeddedJobAdmission, SweepGivesAQueuedRecordWithoutATaskANewOne) {
  ServiceBackend b = BackendWithDepth(10);
  auto admitted = b.admission->Admit(AlignRequest(), TaskOf);
  ASSERT_TRUE(admitted.ok());
  // A record written without the admission (as a two-step writer that died in between).
  auto orphan = b.jobs->Create(AlignRequest());
  ASSERT_TRUE(orphan.ok());

  // Younger than the grace period: left alone.
  auto early = b.admission->SweepOrphans(std::chrono::hours(1), TaskOf);
  ASSERT_TRUE(early.ok()) << early.status().ToString();
  EXPECT_TRUE(early->empty());

  auto swept = b.admission->SweepOrphans(std::chrono::milliseconds(0), TaskOf);
  ASSERT_TRUE(swept.ok()) << swept.status().ToString();
  EXPECT_EQ(*swept, std::vector<std::string>{orphan->record.job_id});
  EXPECT_EQ(b.queue->Stats()->depth(), 2);
  EXPECT_TRUE(*b.queue->HoldsTaskOf(orphan->record.job_id));

  auto again = b.admission->SweepOrphans(std::chrono::milliseconds(0), TaskOf);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->empty()) << "a job with a task is never enqueued twice";
}

TEST(EmbeddedJobIds, AreUniqueAndCarry128RandomBits) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) {
    auto id = NewJobId();
    ASSERT_TRUE(id.ok());
    ASSERT_EQ(id->size(), 4U + 32U);
    EXPECT_EQ(id->rfind("job-", 0), 0U);
    EXPECT_EQ(id->find_first_not_of("0123456789abcdef", 4), std::string::npos);
    ids.insert(*id);
  }
  EXPECT_EQ(ids.size(), 1000U);
}

}  // namespace
}  // namespace sgalign::service

#include "service/store/embedded_stores.h"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

namespace sgalign::service {
namespace {

struct FakeWallClock {
  std::atomic<std::int64_t> seconds{1'700'000'000};
  WallTime Now() const { return WallTime(std::chrono::seconds(seconds.load())); }
};

EmbeddedStoreOptions OptionsWith(FakeWallClock* clock) {
  EmbeddedStoreOptions options;
  options.result_ttl = std::chrono::seconds(60);
  options.scene_ttl = std::chrono::seconds(60);
  options.now = [clock] { return clock->Now(); };
  return options;
}

JobRecord Request(const std::string& key = "", const std::string& digest = "d1") {
  JobRecord r;
  r.kind = JobKind::kAlign;
  r.request = "spec";
  r.request_digest = digest;
  r.idempotency_key = key;
  return r;
}

TEST(EmbeddedJobStore, CreateAssignsAQueuedRecord) {
  auto store = NewEmbeddedJobStore();
  auto created = store->Create(Request());
  ASSERT_TRUE(created.ok());
  EXPECT_TRUE(created->created);
  EXPECT_FALSE(created->record.job_id.empty());
  EXPECT_EQ(created->record.state, JobState::kQueued);
  auto got = store->Get(created->record.job_id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->request, "spec");
}

TEST(EmbeddedJobStore, SameIdempotencyKeyReturnsTheSameJob) {
  auto store = NewEmbeddedJobStore();
  auto first = store->Create(Request("key-1"));
  auto second = store->Create(Request("key-1"));
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_FALSE(second->created);
  EXPECT_EQ(second->record.job_id, first->record.job_id);
  EXPECT_NE(store->Create(Request("key-2"))->record.job_id, first->record.job_id);
}

TEST(EmbeddedJobStore, SameIdempotencyKeyWithAnotherRequestIsAConflict) {
  auto store = NewEmbeddedJobStore();
  ASSERT_TRUE(store->Create(Request("key-1", "d1")).ok());
  EXPECT_EQ(store->Create(Request("key-1", "d2")).status().code(), StatusCode::kAlreadyExists);
}

TEST(EmbeddedJobStore, FirstTerminalWriteWins) {
  auto store = NewEmbeddedJobStore();
  const std::string id = store->Create(Request())->record.job_id;
  ASSERT_TRUE(store->MarkRunning(id, "w1").ok());
  auto first = store->Finish(id, {JobState::kSucceeded, "result-1", {}});
  auto second = store->Finish(id, {JobState::kSucceeded, "result-2", {}});
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_TRUE(first->applied);
  EXPECT_FALSE(second->applied);
  EXPECT_EQ(store->Get(id)->result, "result-1");
  EXPECT_EQ(store->MarkRunning(id, "w2").status().code(), StatusCode::kFailedPrecondition);
}

TEST(EmbeddedJobStore, CancelEndsAQueuedJobAndLeavesAFinishedOneAlone) {
  auto store = NewEmbeddedJobStore();
  const std::string queued = store->Create(Request())->record.job_id;
  auto cancelled = store->Cancel(queued);
  EXPECT_EQ(cancelled->state, JobState::kCancelled);
  EXPECT_EQ(cancelled->error.code(), StatusCode::kCancelled);
  EXPECT_FALSE(store->Finish(queued, {JobState::kSucceeded, "late", {}})->applied);

  const std::string done = store->Create(Request())->record.job_id;
  ASSERT_TRUE(store->Finish(done, {JobState::kSucceeded, "r", {}}).ok());
  EXPECT_EQ(store->Cancel(done)->state, JobState::kSucceeded);
}

TEST(EmbeddedJobStore, ProgressNeverGoesBackwards) {
  auto store = NewEmbeddedJobStore();
  const std::string id = store->Create(Request())->record.job_id;
  ASSERT_TRUE(store->UpdateProgress(id, 5, 10).ok());
  ASSERT_TRUE(store->UpdateProgress(id, 3, 0).ok());  // a slower worker reporting late
  EXPECT_EQ(store->Get(id)->progress.done, 5);
  EXPECT_EQ(store->Get(id)->progress.total, 10);
}

TEST(EmbeddedJobStore, PartResultsAreIdempotent) {
  auto store = NewEmbeddedJobStore();
  const std::string id = store->Create(Request())->record.job_id;
  EXPECT_EQ(*store->PutPartResult(id, 1, "edge-1"), 1);
  EXPECT_EQ(*store->PutPartResult(id, 1, "edge-1-again"), 1);
  EXPECT_EQ(*store->PutPartResult(id, 2, "edge-2"), 2);
  auto parts = store->GetPartResults(id);
  EXPECT_EQ(parts->at(1), "edge-1");
  ASSERT_TRUE(store->Cancel(id).ok());
  EXPECT_EQ(store->PutPartResult(id, 3, "x").status().code(), StatusCode::kFailedPrecondition);
}

TEST(EmbeddedJobStore, FinishedJobsExpireAfterTheirTtl) {
  FakeWallClock clock;
  auto store = NewEmbeddedJobStore(OptionsWith(&clock));
  const std::string done = store->Create(Request("key"))->record.job_id;
  const std::string queued = store->Create(Request())->record.job_id;
  ASSERT_TRUE(store->Finish(done, {JobState::kSucceeded, "r", {}}).ok());
  clock.seconds += 61;
  EXPECT_EQ(store->Get(done).status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(store->Get(queued).ok());  // unfinished jobs do not expire
  // The key is free again.
  EXPECT_TRUE(store->Create(Request("key"))->created);
}

TEST(EmbeddedJobStore, WaitForChangeWakesOnAChange) {
  auto store = NewEmbeddedJobStore();
  const JobRecord r = store->Create(Request())->record;
  std::thread finisher([&] { (void)store->Finish(r.job_id, {JobState::kSucceeded, "r", {}}); });
  auto changed = store->WaitForChange(r.job_id, r.version, std::chrono::seconds(60));
  finisher.join();
  ASSERT_TRUE(changed.ok());
  EXPECT_GT(changed->version, r.version);
}

TEST(EmbeddedJobStore, ListPagesNewestFirstWithFilters) {
  FakeWallClock clock;
  auto store = NewEmbeddedJobStore(OptionsWith(&clock));
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) {
    ids.push_back(store->Create(Request())->record.job_id);
    clock.seconds += 1;
  }
  ASSERT_TRUE(store->Cancel(ids[1]).ok());
  JobListFilter filter;
  filter.page_size = 2;
  auto page1 = store->List(filter);
  ASSERT_EQ(page1->jobs.size(), 2U);
  EXPECT_EQ(page1->jobs[0].job_id, ids[4]);
  EXPECT_EQ(page1->jobs[1].job_id, ids[3]);
  filter.page_token = page1->next_page_token;
  auto page2 = store->List(filter);
  EXPECT_EQ(page2->jobs[0].job_id, ids[2]);
  JobListFilter cancelled;
  cancelled.state = JobState::kCancelled;
  auto only = store->List(cancelled);
  ASSERT_EQ(only->jobs.size(), 1U);
  EXPECT_EQ(only->jobs[0].job_id, ids[1]);
  JobListFilter bad;
  bad.page_token = "garbage";
  EXPECT_EQ(store->List(bad).status().code(), StatusCode::kInvalidArgument);
}

TEST(EmbeddedSceneStore, SameSceneIsStoredOnce) {
  auto store = NewEmbeddedSceneStore();
  EXPECT_TRUE(*store->Put("sha256:a", "bytes"));
  EXPECT_FALSE(*store->Put("sha256:a", "bytes"));
  EXPECT_EQ(store->Stats()->scenes, 1);
  EXPECT_EQ(store->Stats()->bytes, 5);
  EXPECT_EQ(*store->Get("sha256:a"), "bytes");
  EXPECT_EQ(store->Get("sha256:b").status().code(), StatusCode::kNotFound);
}

TEST(EmbeddedSceneStore, UnusedScenesExpireAndUseKeepsThemAlive) {
  FakeWallClock clock;
  auto store = NewEmbeddedSceneStore(OptionsWith(&clock));
  ASSERT_TRUE(store->Put("sha256:used", "u").ok());
  ASSERT_TRUE(store->Put("sha256:idle", "i").ok());
  clock.seconds += 40;
  ASSERT_TRUE(store->Get("sha256:used").ok());
  clock.seconds += 40;
  EXPECT_TRUE(store->Get("sha256:used").ok());
  EXPECT_EQ(store->Get("sha256:idle").status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace sgalign::service

#include <atomic>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "service/redis/redis_keys.h"
#include "service/redis/redis_stores.h"
#include "service/store/tenant.h"
#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::redis {
namespace {

using service::JobKind;
using service::JobListFilter;
using service::JobOutcome;
using service::JobRecord;
using service::JobState;
using service::JobStore;
using std::chrono::milliseconds;

JobRecord NewAlignJob(std::string request = "align-request", std::string key = "") {
  JobRecord record;
  record.kind = JobKind::kAlign;
  record.request = std::move(request);
  record.request_digest = "digest-of-" + record.request;
  record.idempotency_key = std::move(key);
  return record;
}

JobOutcome Succeeded(std::string result) {
  JobOutcome outcome;
  outcome.state = JobState::kSucceeded;
  outcome.result = std::move(result);
  return outcome;
}

class RedisJobStoreTest : public sgalign::testing::RedisServerTest {
 protected:
  void SetUp() override {
    RedisServerTest::SetUp();
    pool_ = std::make_shared<RedisConnectionPool>(server_->Config());
    store_ = MakeStore({});
  }

  std::unique_ptr<JobStore> MakeStore(RedisStoreOptions options) {
    auto store = CreateRedisJobStore(pool_, options);
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    return store.ok() ? std::move(store).value() : nullptr;
  }

  std::string Create(JobRecord record) {
    auto created = store_->Create(std::move(record));
    EXPECT_TRUE(created.ok()) << created.status().ToString();
    return created.ok() ? created->record.job_id : std::string();
  }

  std::int64_t Pttl(const std::string& key) {
    auto lease = pool_->Acquire();
    auto reply = lease->Call({"PTTL", key});
    EXPECT_TRUE(reply.ok());
    return reply.ok() ? reply->AsInteger().value_or(-3) : -3;
  }

  RedisKeys Keys() const { return RedisKeys(server_->Config().key_prefix); }

  // A field of the job's record as stored ("" when absent).
  std::string Field(const std::string& id, const std::string& field) {
    auto lease = pool_->Acquire();
    auto reply = lease->Call({"HGET", Keys().Job(id), field});
    EXPECT_TRUE(reply.ok());
    return reply.ok() ? reply->AsString().value_or("") : "";
  }

  std::shared_ptr<RedisConnectionPool> pool_;
  std::unique_ptr<JobStore> store_;
};

JobRecord TenantJob(const std::string& tenant, std::string key = "", std::string request = "r") {
  JobRecord record = NewAlignJob(std::move(request), std::move(key));
  record.tenant = tenant;
  return record;
}

TEST_F(RedisJobStoreTest, AnotherTenantsReadOfAJobIsNotFoundLikeAnUnknownId) {
  const std::string id = Create(TenantJob("acme"));
  EXPECT_EQ(store_->Get(id)->tenant, "acme");
  EXPECT_TRUE(store_->GetOwned(id, "acme").ok());
  auto other = store_->GetOwned(id, "globex");
  EXPECT_EQ(other.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(other.status().message().find("acme"), std::string::npos);
  // A record written before tenants existed (no tenant field) is the default tenant's.
  const std::string old = Create(NewAlignJob());
  {
    auto lease = pool_->Acquire();
    ASSERT_TRUE(lease->Call({"HDEL", Keys().Job(old), "tenant"}).ok());
  }
  EXPECT_EQ(store_->Get(old)->tenant, "default");
  EXPECT_TRUE(store_->GetOwned(old, "default").ok());
  EXPECT_EQ(store_->GetOwned(old, "acme").status().code(), StatusCode::kNotFound);
}

TEST_F(RedisJobStoreTest, IdempotencyKeysAreScopedToTheTenant) {
  auto acme = store_->Create(TenantJob("acme", "key-1", "r1"));
  auto globex = store_->Create(TenantJob("globex", "key-1", "r2"));  // no conflict
  auto plain = store_->Create(TenantJob("default", "key-1", "r3"));
  ASSERT_TRUE(acme.ok() && globex.ok() && plain.ok()) << globex.status().ToString();
  EXPECT_TRUE(globex->created);
  EXPECT_TRUE(plain->created);
  EXPECT_NE(acme->record.job_id, globex->record.job_id);
  EXPECT_EQ(globex->record.idempotency_key, "key-1") << "the client's key, not the index key";
  auto again = store_->Create(TenantJob("acme", "key-1", "r1"));
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->record.job_id, acme->record.job_id);
  ASSERT_TRUE(store_->Erase(acme->record.job_id).ok());
  auto globex_again = store_->Create(TenantJob("globex", "key-1", "r2"));
  ASSERT_TRUE(globex_again.ok());
  EXPECT_EQ(globex_again->record.job_id, globex->record.job_id);
}

TEST_F(RedisJobStoreTest, ListWithATenantReturnsThatTenantsJobsOnly) {
  const std::string acme = Create(TenantJob("acme"));
  Create(TenantJob("globex"));
  const std::string plain = Create(NewAlignJob());
  JobListFilter filter;
  filter.tenant = "acme";
  auto page = store_->List(filter);
  ASSERT_TRUE(page.ok()) << page.status().ToString();
  ASSERT_EQ(page->jobs.size(), 1U);
  EXPECT_EQ(page->jobs[0].job_id, acme);
  EXPECT_EQ(page->jobs[0].tenant, "acme");
  filter.tenant = "default";
  page = store_->List(filter);
  ASSERT_EQ(page->jobs.size(), 1U);
  EXPECT_EQ(page->jobs[0].job_id, plain);
  filter.tenant.reset();
  EXPECT_EQ(store_->List(filter)->jobs.size(), 3U);
}

TEST_F(RedisJobStoreTest, CreatedJobIsQueuedWithItsRequest) {
  const std::string request("request\0bytes", 13);
  auto created = store_->Create(NewAlignJob(request));
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  EXPECT_TRUE(created->created);
  const JobRecord& record = created->record;
  EXPECT_FALSE(record.job_id.empty());
  EXPECT_EQ(record.state, JobState::kQueued);
  EXPECT_EQ(record.version, 1U);
  EXPECT_EQ(record.attempts, 0);
  EXPECT_GT(record.create_time.time_since_epoch().count(), 0);
  EXPECT_FALSE(record.start_time.has_value());

  auto got = store_->Get(record.job_id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->request, request);
  EXPECT_EQ(got->kind, JobKind::kAlign);
  EXPECT_EQ(got->request_digest, "digest-of-" + request);
}

TEST_F(RedisJobStoreTest, DeadlineAndProgressTotalAreKept) {
  JobRecord record = NewAlignJob();
  record.kind = JobKind::kMosaic;
  const auto deadline = service::WallClock::now() + std::chrono::hours(1);
  record.deadline = deadline;
  record.progress.total = 41;
  const std::string id = Create(record);
  auto got = store_->Get(id);
  ASSERT_TRUE(got.ok());
  ASSERT_TRUE(got->deadline.has_value());
  EXPECT_EQ(
      std::chrono::duration_cast<std::chrono::microseconds>(*got->deadline - deadline).count(), 0);
  EXPECT_EQ(got->progress.total, 41);
  EXPECT_EQ(got->kind, JobKind::kMosaic);
}

TEST_F(RedisJobStoreTest, UnknownJobIsNotFound) {
  EXPECT_EQ(store_->Get("job-nope").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->MarkRunning("job-nope", "w").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->Finish("job-nope", Succeeded("r")).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->PutPartResult("job-nope", 0, "x").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->Erase("job-nope").code(), StatusCode::kNotFound);
}

TEST_F(RedisJobStoreTest, IdempotencyKeyReturnsTheExistingJob) {
  const std::string first = Create(NewAlignJob("req", "client-key-1"));
  auto again = store_->Create(NewAlignJob("req", "client-key-1"));
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->record.job_id, first);
  auto count = store_->Count();
  ASSERT_TRUE(count.ok());
  EXPECT_EQ(*count, 1);
}

TEST_F(RedisJobStoreTest, IdempotencyKeyWithAnotherRequestIsAlreadyExists) {
  Create(NewAlignJob("req", "client-key-1"));
  auto conflict = store_->Create(NewAlignJob("other request", "client-key-1"));
  ASSERT_FALSE(conflict.ok());
  EXPECT_EQ(conflict.status().code(), StatusCode::kAlreadyExists);
  EXPECT_NE(conflict.status().message().find("client-key-1"), std::string::npos);
}

TEST_F(RedisJobStoreTest, ConcurrentCreatesWithOneKeyMakeOneJob) {
  std::vector<std::thread> clients;
  std::mutex mutex;
  std::set<std::string> ids;
  std::atomic<int> created{0};
  for (int t = 0; t < 8; ++t) {
    clients.emplace_back([&] {
      auto result = store_->Create(NewAlignJob("req", "retrying-client"));
      ASSERT_TRUE(result.ok()) << result.status().ToString();
      if (result->created) ++created;
      std::lock_guard lock(mutex);
      ids.insert(result->record.job_id);
    });
  }
  for (std::thread& client : clients) client.join();
  EXPECT_EQ(created.load(), 1);
  EXPECT_EQ(ids.size(), 1U);
}

TEST_F(RedisJobStoreTest, MarkRunningCountsAttemptsAndKeepsTheFirstStartTime) {
  const std::string id = Create(NewAlignJob());
  auto first = store_->MarkRunning(id, "worker-a");
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(first->state, JobState::kRunning);
  EXPECT_EQ(first->attempts, 1);
  EXPECT_EQ(first->worker_id, "worker-a");
  ASSERT_TRUE(first->start_time.has_value());
  auto second = store_->MarkRunning(id, "worker-b");
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->attempts, 2);
  EXPECT_EQ(second->worker_id, "worker-b");
  EXPECT_EQ(second->start_time, first->start_time);
  EXPECT_GT(second->version, first->version);
}

TEST_F(RedisJobStoreTest, MarkRunningOnATerminalJobIsFailedPrecondition) {
  const std::string id = Create(NewAlignJob());
  ASSERT_TRUE(store_->Cancel(id).ok());
  auto running = store_->MarkRunning(id, "worker-a");
  ASSERT_FALSE(running.ok());
  EXPECT_EQ(running.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(running.status().message().find("cancelled"), std::string::npos);
}

TEST_F(RedisJobStoreTest, MarkQueuedHandsARunningJobBack) {
  const std::string id = Create(NewAlignJob());
  ASSERT_TRUE(store_->MarkRunning(id, "worker-a").ok());
  ASSERT_TRUE(store_->MarkQueued(id).ok());
  auto got = store_->Get(id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->state, JobState::kQueued);
  EXPECT_EQ(got->attempts, 1);
}

TEST_F(RedisJobStoreTest, FirstTerminalWriteWins) {
  const std::string id = Create(NewAlignJob());
  ASSERT_TRUE(store_->MarkRunning(id, "worker-a").ok());
  auto first = store_->Finish(id, Succeeded("result-of-a"));
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_TRUE(first->applied);
  EXPECT_EQ(first->record.state, JobState::kSucceeded);
  EXPECT_TRUE(first->record.end_time.has_value());

  JobOutcome failure;
  failure.state = JobState::kFailed;
  failure.error = Internal("late failure");
  auto second = store_->Finish(id, failure);
  ASSERT_TRUE(second.ok());
  EXPECT_FALSE(second->applied);
  EXPECT_EQ(second->record.state, JobState::kSucceeded);
  EXPECT_EQ(second->record.result, "result-of-a");
  EXPECT_EQ(second->record.version, first->record.version);
}

// The record counts its terminal writes: one applied, every later one refused and counted apart
// (what the soak command reads to prove no result is stored twice).
TEST_F(RedisJobStoreTest, TheRecordCountsAppliedAndRefusedTerminalWrites) {
  const std::string id = Create(NewAlignJob());
  EXPECT_EQ(Field(id, "finishes"), "");
  ASSERT_TRUE(store_->Finish(id, Succeeded("result-of-a")).ok());
  EXPECT_EQ(Field(id, "finishes"), "1");
  EXPECT_EQ(Field(id, "late_finishes"), "");
  const std::uint64_t version = store_->Get(id)->version;
  ASSERT_FALSE(store_->Finish(id, Succeeded("result-of-b"))->applied);
  ASSERT_TRUE(store_->Cancel(id).ok());
  EXPECT_EQ(Field(id, "finishes"), "1");
  EXPECT_EQ(Field(id, "late_finishes"), "2");
  auto after = store_->Get(id);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->version, version) << "a refused write changes nothing a waiter sees";
  EXPECT_EQ(after->result, "result-of-a");
  EXPECT_GT(Pttl(Keys().Job(id)), 0) << "the counters keep the record's TTL";
}

TEST_F(RedisJobStoreTest, TwoWorkersFinishingTogetherStoreOneResult) {
  const std::string id = Create(NewAlignJob());
  std::atomic<int> applied{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < 8; ++w) {
    workers.emplace_back([&, w] {
      auto finished = store_->Finish(id, Succeeded(fmt::format("result-{}", w)));
      ASSERT_TRUE(finished.ok());
      if (finished->applied) ++applied;
    });
  }
  for (std::thread& worker : workers) worker.join();
  EXPECT_EQ(applied.load(), 1);
  auto got = store_->Get(id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->result.rfind("result-", 0), 0U);
  EXPECT_EQ(Field(id, "finishes"), "1");
  EXPECT_EQ(Field(id, "late_finishes"), "7");
}

TEST_F(RedisJobStoreTest, FailedJobCarriesItsErrorCodeAndMessage) {
  const std::string id = Create(NewAlignJob());
  JobOutcome failure;
  failure.state = JobState::kFailed;
  failure.error = InvalidArgument("object 3: NaN point");
  ASSERT_TRUE(store_->Finish(id, failure).ok());
  auto got = store_->Get(id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->state, JobState::kFailed);
  EXPECT_EQ(got->error.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(got->error.message(), "object 3: NaN point");
  EXPECT_TRUE(got->result.empty());
}

TEST_F(RedisJobStoreTest, FinishNeedsATerminalState) {
  const std::string id = Create(NewAlignJob());
  JobOutcome running;
  running.state = JobState::kRunning;
  EXPECT_EQ(store_->Finish(id, running).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(RedisJobStoreTest, TerminalRecordsExpireAndActiveOnesDoNot) {
  RedisStoreOptions options;
  options.result_ttl = std::chrono::seconds(60);
  store_ = MakeStore(options);
  const std::string done = Create(NewAlignJob("a", "key-a"));
  const std::string active = Create(NewAlignJob("b"));
  ASSERT_TRUE(store_->PutPartResult(done, 0, "edge").ok());
  ASSERT_TRUE(store_->Finish(done, Succeeded("r")).ok());

  for (const std::string& key :
       {Keys().Job(done), Keys().JobParts(done), Keys().Idempotency("key-a")}) {
    const std::int64_t ttl = Pttl(key);
    EXPECT_GT(ttl, 0) << key;
    EXPECT_LE(ttl, 60'000) << key;
  }
  EXPECT_EQ(Pttl(Keys().Job(active)), -1);  // no expiry
}

TEST_F(RedisJobStoreTest, ExpiredResultIsNotFoundAndLeavesTheListing) {
  RedisStoreOptions options;
  options.result_ttl = std::chrono::seconds(1);
  store_ = MakeStore(options);
  const std::string id = Create(NewAlignJob());
  ASSERT_TRUE(store_->Finish(id, Succeeded("r")).ok());
  // Wait (bounded) for Redis to expire the record.
  for (int i = 0; i < 300 && store_->Get(id).ok(); ++i) {
    std::this_thread::sleep_for(milliseconds(20));
  }
  EXPECT_EQ(store_->Get(id).status().code(), StatusCode::kNotFound);
  auto count = store_->Count();
  ASSERT_TRUE(count.ok());
  EXPECT_EQ(*count, 0);
  auto page = store_->List({});
  ASSERT_TRUE(page.ok());
  EXPECT_TRUE(page->jobs.empty());
}

TEST_F(RedisJobStoreTest, CancelEndsAQueuedJobAndLeavesATerminalOneAlone) {
  const std::string id = Create(NewAlignJob());
  auto cancelled = store_->Cancel(id);
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(cancelled->state, JobState::kCancelled);
  EXPECT_EQ(cancelled->error.code(), StatusCode::kCancelled);
  EXPECT_EQ(cancelled->error.message(), "cancelled by client");

  const std::string finished = Create(NewAlignJob("other"));
  ASSERT_TRUE(store_->Finish(finished, Succeeded("r")).ok());
  auto unchanged = store_->Cancel(finished);
  ASSERT_TRUE(unchanged.ok());
  EXPECT_EQ(unchanged->state, JobState::kSucceeded);
  EXPECT_EQ(unchanged->result, "r");
}

TEST_F(RedisJobStoreTest, ProgressNeverGoesDownAndSucceedingCompletesIt) {
  const std::string id = Create(NewAlignJob());
  ASSERT_TRUE(store_->UpdateProgress(id, 5, 10).ok());
  ASSERT_TRUE(store_->UpdateProgress(id, 3, 0).ok());
  auto got = store_->Get(id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->progress.done, 5);
  EXPECT_EQ(got->progress.total, 10);
  const std::uint64_t version = got->version;
  ASSERT_TRUE(store_->UpdateProgress(id, 4, 10).ok());
  auto same = store_->Get(id);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->version, version);  // nothing changed, no new version
  auto finished = store_->Finish(id, Succeeded("r"));
  ASSERT_TRUE(finished.ok());
  EXPECT_EQ(finished->record.progress.done, 10);
}

TEST_F(RedisJobStoreTest, WaitForChangeReturnsWhenAnotherProcessChangesTheJob) {
  const std::string id = Create(NewAlignJob());
  auto other_store = MakeStore({});  // as if in another process: separate object, same Redis
  std::thread worker([&] {
    std::this_thread::sleep_for(milliseconds(100));
    ASSERT_TRUE(other_store->MarkRunning(id, "worker-a").ok());
  });
  auto changed = store_->WaitForChange(id, 1, std::chrono::seconds(30));
  worker.join();
  ASSERT_TRUE(changed.ok()) << changed.status().ToString();
  EXPECT_EQ(changed->state, JobState::kRunning);
  EXPECT_GT(changed->version, 1U);
}

TEST_F(RedisJobStoreTest, WaitForChangeReturnsTheCurrentRecordWhenNothingChanges) {
  const std::string id = Create(NewAlignJob());
  auto same = store_->WaitForChange(id, 1, milliseconds(50));
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->version, 1U);
  EXPECT_EQ(store_->WaitForChange("job-nope", 0, milliseconds(10)).status().code(),
            StatusCode::kNotFound);
}

TEST_F(RedisJobStoreTest, PartResultsAreWrittenOnceAndRefusedAfterTheJobEnds) {
  const std::string id = Create(NewAlignJob());
  auto one = store_->PutPartResult(id, 3, "edge-3");
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(*one, 1);
  auto again = store_->PutPartResult(id, 3, "edge-3-redelivered");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, 1);
  auto two = store_->PutPartResult(id, 7, std::string("e\0dge", 5));
  ASSERT_TRUE(two.ok());
  EXPECT_EQ(*two, 2);
  auto parts = store_->GetPartResults(id);
  ASSERT_TRUE(parts.ok());
  EXPECT_EQ(parts->at(3), "edge-3");
  EXPECT_EQ(parts->at(7), std::string("e\0dge", 5));

  ASSERT_TRUE(store_->Finish(id, Succeeded("r")).ok());
  EXPECT_EQ(store_->PutPartResult(id, 9, "late").status().code(), StatusCode::kFailedPrecondition);
}

TEST_F(RedisJobStoreTest, ListingIsNewestFirstAndPagesCoverEveryJobOnce) {
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i) ids.push_back(Create(NewAlignJob(fmt::format("r{}", i))));
  std::vector<std::string> listed;
  JobListFilter filter;
  filter.page_size = 3;
  int pages = 0;
  do {
    auto page = store_->List(filter);
    ASSERT_TRUE(page.ok()) << page.status().ToString();
    for (const JobRecord& record : page->jobs) {
      EXPECT_TRUE(record.request.empty());
      listed.push_back(record.job_id);
    }
    filter.page_token = page->next_page_token;
    ++pages;
  } while (!filter.page_token.empty() && pages < 10);
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(listed, std::vector<std::string>(ids.rbegin(), ids.rend()));
}

TEST_F(RedisJobStoreTest, ListingFiltersByStateAndKind) {
  const std::string queued = Create(NewAlignJob("q"));
  const std::string done = Create(NewAlignJob("d"));
  JobRecord mosaic = NewAlignJob("m");
  mosaic.kind = JobKind::kMosaic;
  const std::string mosaic_id = Create(mosaic);
  ASSERT_TRUE(store_->Finish(done, Succeeded("r")).ok());

  JobListFilter by_state;
  by_state.state = JobState::kSucceeded;
  auto succeeded = store_->List(by_state);
  ASSERT_TRUE(succeeded.ok());
  ASSERT_EQ(succeeded->jobs.size(), 1U);
  EXPECT_EQ(succeeded->jobs[0].job_id, done);
  EXPECT_TRUE(succeeded->jobs[0].result.empty());

  JobListFilter by_kind;
  by_kind.kind = JobKind::kMosaic;
  auto mosaics = store_->List(by_kind);
  ASSERT_TRUE(mosaics.ok());
  ASSERT_EQ(mosaics->jobs.size(), 1U);
  EXPECT_EQ(mosaics->jobs[0].job_id, mosaic_id);
  (void)queued;
}

TEST_F(RedisJobStoreTest, FilteredListingBeyondTheScanLimitContinuesWithAToken) {
  RedisStoreOptions options;
  options.list_scan_limit = 4;
  store_ = MakeStore(options);
  const std::string oldest = Create(NewAlignJob("wanted"));
  ASSERT_TRUE(store_->Finish(oldest, Succeeded("r")).ok());
  for (int i = 0; i < 10; ++i) Create(NewAlignJob(fmt::format("r{}", i)));

  JobListFilter filter;
  filter.state = JobState::kSucceeded;
  std::vector<std::string> found;
  for (int call = 0; call < 10; ++call) {
    auto page = store_->List(filter);
    ASSERT_TRUE(page.ok());
    for (const JobRecord& record : page->jobs) found.push_back(record.job_id);
    if (page->next_page_token.empty()) break;
    filter.page_token = page->next_page_token;
  }
  EXPECT_EQ(found, std::vector<std::string>{oldest});
}

TEST_F(RedisJobStoreTest, MalformedPageTokenIsInvalidArgument) {
  JobListFilter filter;
  filter.page_token = "not-a-token";
  EXPECT_EQ(store_->List(filter).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(RedisJobStoreTest, EraseRemovesTheRecordAndFreesItsIdempotencyKey) {
  const std::string id = Create(NewAlignJob("req", "key-1"));
  ASSERT_TRUE(store_->Erase(id).ok());
  EXPECT_EQ(store_->Get(id).status().code(), StatusCode::kNotFound);
  auto again = store_->Create(NewAlignJob("req", "key-1"));
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->created);
  EXPECT_NE(again->record.job_id, id);
}

TEST_F(RedisJobStoreTest, RecordsSurviveARedisRestart) {
  const std::string id = Create(NewAlignJob("req", "key-1"));
  ASSERT_TRUE(store_->MarkRunning(id, "worker-a").ok());
  ASSERT_TRUE(server_->Restart().ok());
  auto got = store_->Get(id);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->state, JobState::kRunning);
  EXPECT_EQ(got->request, "req");
  auto again = store_->Create(NewAlignJob("req", "key-1"));
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
}

}  // namespace
}  // namespace sgalign::redis

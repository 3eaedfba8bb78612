#include "service/store/embedded_stores.h"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "service/store/scene_keepalive.h"
#include "service/store/tenant.h"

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

namespace sgalign::service {
namespace {

JobRecord RequestOf(const std::string& tenant, const std::string& key = "",
                    const std::string& digest = "d1") {
  JobRecord r = Request(key, digest);
  r.tenant = tenant;
  return r;
}

TEST(EmbeddedJobStore, AnotherTenantsReadOfAJobIsNotFoundLikeAnUnknownId) {
  auto store = NewEmbeddedJobStore();
  auto created = store->Create(RequestOf("acme"));
  ASSERT_TRUE(created.ok());
  const std::string id = created->record.job_id;
  EXPECT_EQ(store->Get(id)->tenant, "acme");
  EXPECT_TRUE(store->GetOwned(id, "acme").ok());
  auto other = store->GetOwned(id, "globex");
  auto unknown = store->GetOwned("job-0123456789abcdef0123456789abcdef", "globex");
  EXPECT_EQ(other.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(unknown.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(other.status().message().find("acme"), std::string::npos);
  EXPECT_EQ(store->GetOwned(store->Create(Request())->record.job_id, "default").ok(), true)
      << "a record created without a tenant is the default tenant's";
}

TEST(EmbeddedJobStore, IdempotencyKeysAreScopedToTheTenant) {
  auto store = NewEmbeddedJobStore();
  auto acme = store->Create(RequestOf("acme", "key-1", "d1"));
  auto globex = store->Create(RequestOf("globex", "key-1", "d2"));  // no conflict: other tenant
  auto plain = store->Create(RequestOf("default", "key-1", "d3"));
  ASSERT_TRUE(acme.ok() && globex.ok() && plain.ok()) << globex.status().ToString();
  EXPECT_TRUE(globex->created);
  EXPECT_TRUE(plain->created);
  EXPECT_NE(acme->record.job_id, globex->record.job_id);
  EXPECT_EQ(globex->record.idempotency_key, "key-1");
  auto again = store->Create(RequestOf("acme", "key-1", "d1"));
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->record.job_id, acme->record.job_id);
  ASSERT_TRUE(store->Erase(acme->record.job_id).ok());
  auto globex_again = store->Create(RequestOf("globex", "key-1", "d2"));
  EXPECT_EQ(globex_again->record.job_id, globex->record.job_id)
      << "erasing acme's key kept globex's";
}

TEST(EmbeddedJobStore, ListWithATenantReturnsThatTenantsJobsOnly) {
  auto store = NewEmbeddedJobStore();
  const std::string acme = store->Create(RequestOf("acme"))->record.job_id;
  ASSERT_TRUE(store->Create(RequestOf("globex")).ok());
  const std::string old = store->Create(Request())->record.job_id;  // no tenant: default
  JobListFilter filter;
  filter.tenant = "acme";
  auto page = store->List(filter);
  ASSERT_TRUE(page.ok());
  ASSERT_EQ(page->jobs.size(), 1U);
  EXPECT_EQ(page->jobs[0].job_id, acme);
  filter.tenant = "default";
  page = store->List(filter);
  ASSERT_EQ(page->jobs.size(), 1U);
  EXPECT_EQ(page->jobs[0].job_id, old);
  filter.tenant.reset();
  EXPECT_EQ(store->List(filter)->jobs.size(), 3U);
}

TEST(EmbeddedSceneStore, ATenantsSceneIsNotFoundUnderAnotherTenantsKey) {
  auto store = NewEmbeddedSceneStore();
  const std::string ref = "sha256:" + std::string(64, 'a');
  ASSERT_TRUE(store->Put(SceneStoreKey("acme", ref), "scene").ok());
  EXPECT_EQ(store->Get(SceneStoreKey("acme", ref)).value(), "scene");
  EXPECT_EQ(store->Get(SceneStoreKey("globex", ref)).status().code(), StatusCode::kNotFound);
  EXPECT_FALSE(store->Contains(SceneStoreKey("globex", ref)).value());
  EXPECT_FALSE(store->Contains(ref).value()) << "nor under the default tenant's (unscoped) key";
}

TEST(TenantScope, DefaultTenantKeysAreUnscopedAndOthersCannotCollide) {
  EXPECT_EQ(SceneStoreKey("default", "sha256:ab"), "sha256:ab");
  EXPECT_EQ(SceneStoreKey("", "sha256:ab"), "sha256:ab");
  EXPECT_EQ(SceneStoreKey("acme", "sha256:ab"), "acme/sha256:ab");
  EXPECT_EQ(IdempotencyIndexKey("default", "k"), "k");
  EXPECT_EQ(IdempotencyIndexKey("acme", "k"), "acme k");  // a client key holds no space
  EXPECT_EQ(IdempotencyIndexKey("acme", ""), "");
  EXPECT_EQ(IdempotencyKeyOfIndexKey("acme", "acme k"), "k");
  EXPECT_EQ(IdempotencyKeyOfIndexKey("default", "acme k"), "acme k");
  EXPECT_TRUE(IsValidTenantName("globex-2.eu_west"));
  for (const char* bad : {"", "a b", "a/b", "a:b", "\xc3\xa9"})
    EXPECT_FALSE(IsValidTenantName(bad)) << bad;
  EXPECT_FALSE(IsValidTenantName(std::string(65, 'a')));
}

}  // namespace
}  // namespace sgalign::service

namespace sgalign::service {
namespace {

// The request of these records is the ref of the one scene they read.
std::vector<std::string> SceneKeysOfRecord(const JobRecord& record) {
  return {SceneStoreKey(record.tenant, record.request)};
}

JobRecord JobReading(const std::string& ref, const std::string& tenant = "") {
  JobRecord r;
  r.kind = JobKind::kAlign;
  r.request = ref;
  r.request_digest = "d";
  r.tenant = tenant;
  return r;
}

TEST(SceneKeepAlive, ScenesOfQueuedAndRunningJobsOutliveTheirTtlAndOthersExpire) {
  FakeWallClock clock;
  auto jobs = NewEmbeddedJobStore(OptionsWith(&clock));
  auto scenes = NewEmbeddedSceneStore(OptionsWith(&clock));  // scene_ttl 60 s
  for (const std::string key :
       {"sha256:queued", "sha256:running", "sha256:done", "sha256:idle", "acme/sha256:t"}) {
    ASSERT_TRUE(scenes->Put(key, "bytes").ok());
  }
  ASSERT_TRUE(jobs->Create(JobReading("sha256:queued")).ok());
  const std::string running = jobs->Create(JobReading("sha256:running"))->record.job_id;
  ASSERT_TRUE(jobs->MarkRunning(running, "w1").ok());
  const std::string done = jobs->Create(JobReading("sha256:done"))->record.job_id;
  ASSERT_TRUE(jobs->MarkRunning(done, "w1").ok());
  ASSERT_TRUE(jobs->Finish(done, JobOutcome{}).ok());
  ASSERT_TRUE(jobs->Create(JobReading("sha256:t", "acme")).ok());
  ASSERT_TRUE(jobs->Create(JobReading("sha256:never-uploaded")).ok());
  ASSERT_EQ(SceneStoreKey("acme", "sha256:t"), "acme/sha256:t");

  for (int pass = 0; pass < 3; ++pass) {  // 120 s: twice the scene TTL
    clock.seconds += 40;
    auto kept = KeepScenesOfUnfinishedJobsAlive(*jobs, *scenes, SceneKeysOfRecord);
    ASSERT_TRUE(kept.ok()) << kept.status().ToString();
    EXPECT_EQ(kept->jobs, 4);
    EXPECT_EQ(kept->scenes, 3);
    EXPECT_EQ(kept->missing, 1);
  }
  EXPECT_TRUE(*scenes->Contains("sha256:queued"));
  EXPECT_TRUE(*scenes->Contains("sha256:running"));
  EXPECT_TRUE(*scenes->Contains("acme/sha256:t"));
  EXPECT_FALSE(*scenes->Contains("sha256:done"));
  EXPECT_FALSE(*scenes->Contains("sha256:idle"));
}

TEST(EmbeddedSceneStore, TouchRestartsTheTtlOfAStoredSceneOnly) {
  FakeWallClock clock;
  auto store = NewEmbeddedSceneStore(OptionsWith(&clock));
  ASSERT_TRUE(store->Put("sha256:a", "a").ok());
  clock.seconds += 40;
  EXPECT_TRUE(*store->Touch("sha256:a"));
  EXPECT_FALSE(*store->Touch("sha256:b"));
  clock.seconds += 40;
  EXPECT_TRUE(*store->Contains("sha256:a"));
  clock.seconds += 40;
  EXPECT_FALSE(*store->Touch("sha256:a")) << "expired";
}

}  // namespace
}  // namespace sgalign::service

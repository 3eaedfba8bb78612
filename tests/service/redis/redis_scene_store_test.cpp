#include <thread>

#include <gtest/gtest.h>

#include "service/redis/redis_keys.h"
#include "service/redis/redis_stores.h"
#include "service/store/scene_keepalive.h"
#include "service/store/tenant.h"
#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::redis {
namespace {

using service::SceneStore;
using std::chrono::milliseconds;

const std::string kRefA = "sha256:" + std::string(64, 'a');
const std::string kRefB = "sha256:" + std::string(64, 'b');

class RedisSceneStoreTest : public sgalign::testing::RedisServerTest {
 protected:
  void SetUp() override {
    RedisServerTest::SetUp();
    pool_ = std::make_shared<RedisConnectionPool>(server_->Config());
  }

  std::unique_ptr<SceneStore> MakeStore(RedisStoreOptions options = {}) {
    auto store = CreateRedisSceneStore(pool_, options);
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    return store.ok() ? std::move(store).value() : nullptr;
  }

  std::int64_t Pttl(const std::string& ref) {
    auto lease = pool_->Acquire();
    auto reply = lease->Call({"PTTL", RedisKeys(server_->Config().key_prefix).Scene(ref)});
    return reply.ok() ? reply->AsInteger().value_or(-3) : -3;
  }

  std::shared_ptr<RedisConnectionPool> pool_;
};

TEST_F(RedisSceneStoreTest, TouchRestartsTheTtlOfAStoredSceneOnly) {
  auto store = MakeStore();
  ASSERT_TRUE(store->Put(kRefA, "scene").ok());
  {
    auto lease = pool_->Acquire();
    ASSERT_TRUE(
        lease->Call({"PEXPIRE", RedisKeys(server_->Config().key_prefix).Scene(kRefA), "5000"})
            .ok());
  }
  EXPECT_TRUE(store->Touch(kRefA).value());
  EXPECT_GT(Pttl(kRefA), 3600 * 1000);
  EXPECT_FALSE(store->Touch(kRefB).value());
  EXPECT_FALSE(store->Contains(kRefB).value()) << "a touch creates nothing";
}

// Scenes of QUEUED and RUNNING jobs get their TTL restarted; a finished job's and an
// unreferenced scene keep the short TTL they were given.
TEST_F(RedisSceneStoreTest, ScenesOfUnfinishedJobsHaveTheirTtlRestarted) {
  auto scenes = MakeStore();
  auto jobs_or = CreateRedisJobStore(pool_);
  ASSERT_TRUE(jobs_or.ok()) << jobs_or.status().ToString();
  service::JobStore& jobs = **jobs_or;
  const std::string kRefC = "sha256:" + std::string(64, 'c');
  const std::string kRefD = "sha256:" + std::string(64, 'd');
  const std::string acme = service::SceneStoreKey("acme", kRefC);
  const auto job_reading = [](const std::string& ref, const std::string& tenant) {
    service::JobRecord r;
    r.kind = service::JobKind::kAlign;
    r.request = ref;  // here the request is the ref of the one scene the job reads
    r.request_digest = "d";
    r.tenant = tenant;
    return r;
  };
  const RedisKeys keys(server_->Config().key_prefix);
  for (const std::string& key : {kRefA, kRefB, kRefD, acme}) {
    ASSERT_TRUE(scenes->Put(key, "scene").ok());
    auto lease = pool_->Acquire();
    ASSERT_TRUE(lease->Call({"PEXPIRE", keys.Scene(key), "5000"}).ok());
  }
  ASSERT_TRUE(jobs.Create(job_reading(kRefA, "")).ok());
  const std::string running = jobs.Create(job_reading(kRefB, ""))->record.job_id;
  ASSERT_TRUE(jobs.MarkRunning(running, "w1").ok());
  ASSERT_TRUE(jobs.Create(job_reading(kRefC, "acme")).ok());
  const std::string done = jobs.Create(job_reading(kRefD, ""))->record.job_id;
  ASSERT_TRUE(jobs.MarkRunning(done, "w1").ok());
  ASSERT_TRUE(jobs.Finish(done, service::JobOutcome{}).ok());

  auto kept =
      service::KeepScenesOfUnfinishedJobsAlive(jobs, *scenes, [](const service::JobRecord& record) {
        return std::vector<std::string>{service::SceneStoreKey(record.tenant, record.request)};
      });
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  EXPECT_EQ(kept->jobs, 3);
  EXPECT_EQ(kept->scenes, 3);
  EXPECT_EQ(kept->missing, 0);
  EXPECT_GT(Pttl(kRefA), 3600 * 1000) << "queued job's scene";
  EXPECT_GT(Pttl(kRefB), 3600 * 1000) << "running job's scene";
  EXPECT_GT(Pttl(acme), 3600 * 1000) << "a tenant's queued job's scene";
  EXPECT_LE(Pttl(kRefD), 5000) << "a finished job's scene is not kept";
}

TEST_F(RedisSceneStoreTest, ATenantsSceneIsNotFoundUnderAnotherTenantsKey) {
  auto store = MakeStore();
  ASSERT_TRUE(store->Put(service::SceneStoreKey("acme", kRefA), "scene").ok());
  EXPECT_EQ(store->Get(service::SceneStoreKey("acme", kRefA)).value(), "scene");
  EXPECT_EQ(store->Get(service::SceneStoreKey("globex", kRefA)).status().code(),
            StatusCode::kNotFound);
  EXPECT_FALSE(store->Contains(service::SceneStoreKey("globex", kRefA)).value());
  EXPECT_FALSE(store->Contains(kRefA).value()) << "nor under the default tenant's key";
  EXPECT_GT(Pttl(service::SceneStoreKey("acme", kRefA)), 0) << "a tenant's scene has its TTL";
}

TEST_F(RedisSceneStoreTest, SameSceneIsStoredOnce) {
  auto store = MakeStore();
  const std::string bytes("scene\0points", 12);
  auto first = store->Put(kRefA, bytes);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_TRUE(*first);
  auto second = store->Put(kRefA, bytes);
  ASSERT_TRUE(second.ok());
  EXPECT_FALSE(*second);
  auto got = store->Get(kRefA);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(*got, bytes);
  auto stats = store->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->scenes, 1);
  EXPECT_EQ(stats->bytes, 12);
}

TEST_F(RedisSceneStoreTest, UnknownSceneIsNotFound) {
  auto store = MakeStore();
  EXPECT_EQ(store->Get(kRefB).status().code(), StatusCode::kNotFound);
  auto contains = store->Contains(kRefB);
  ASSERT_TRUE(contains.ok());
  EXPECT_FALSE(*contains);
}

TEST_F(RedisSceneStoreTest, ScenesHaveATtlThatUseRefreshes) {
  RedisStoreOptions options;
  options.scene_ttl = std::chrono::seconds(60);
  auto store = MakeStore(options);
  ASSERT_TRUE(store->Put(kRefA, "bytes").ok());
  const std::int64_t ttl = Pttl(kRefA);
  EXPECT_GT(ttl, 0);
  EXPECT_LE(ttl, 60'000);
  std::this_thread::sleep_for(milliseconds(300));
  const std::int64_t aged = Pttl(kRefA);
  ASSERT_TRUE(store->Get(kRefA).ok());
  EXPECT_GT(Pttl(kRefA), aged);
}

TEST_F(RedisSceneStoreTest, ExpiredSceneIsGoneFromGetAndStats) {
  RedisStoreOptions options;
  options.scene_ttl = std::chrono::seconds(1);
  auto store = MakeStore(options);
  ASSERT_TRUE(store->Put(kRefA, "bytes").ok());
  for (int i = 0; i < 300 && *store->Contains(kRefA); ++i) {
    std::this_thread::sleep_for(milliseconds(20));
  }
  EXPECT_EQ(store->Get(kRefA).status().code(), StatusCode::kNotFound);
  // The index entry may lag the key by a millisecond: wait (bounded) for Stats to catch up.
  StatusOr<service::SceneStoreStats> stats = store->Stats();
  for (int i = 0; i < 100 && stats.ok() && stats->scenes != 0; ++i) {
    std::this_thread::sleep_for(milliseconds(10));
    stats = store->Stats();
  }
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->scenes, 0);
  EXPECT_EQ(stats->bytes, 0);
  // Uploading it again makes it new again.
  auto again = store->Put(kRefA, "bytes");
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(*again);
}

TEST_F(RedisSceneStoreTest, FullStoreAnswersResourceExhausted) {
  RedisStoreOptions options;
  options.max_scene_bytes = 10;
  auto store = MakeStore(options);
  ASSERT_TRUE(store->Put(kRefA, "12345678").ok());
  auto refused = store->Put(kRefB, "12345");
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_FALSE(*store->Contains(kRefB));
  // The scene already there is still accepted (and nothing is counted twice).
  ASSERT_TRUE(store->Put(kRefA, "12345678").ok());
  auto stats = store->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->bytes, 8);
}

TEST_F(RedisSceneStoreTest, ScenesSurviveARedisRestart) {
  auto store = MakeStore();
  ASSERT_TRUE(store->Put(kRefA, "bytes").ok());
  ASSERT_TRUE(server_->Restart().ok());
  auto got = store->Get(kRefA);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(*got, "bytes");
}

}  // namespace
}  // namespace sgalign::redis

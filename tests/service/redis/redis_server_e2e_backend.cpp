// Runs the service's end-to-end suite (tests/service/server_e2e_test.cpp: the whole server over
// gRPC and REST) over the Redis backend instead of the embedded one: one real redis-server for
// the test process, emptied (FLUSHALL) before each test's server starts. The suite itself is
// compiled unchanged (see CMakeLists.txt).
#include <gtest/gtest.h>

#include "service/redis/redis_backend.h"
#include "tests/service/redis/redis_server_fixture.h"
#include "tests/service/server_fixture.h"

namespace sgalign::testing {
namespace {

class RedisBackendEnvironment final : public ::testing::Environment {
 public:
  void SetUp() override {
    auto server = RedisServer::Start();
    ASSERT_TRUE(server.ok()) << server.status().ToString();
    server_ = std::move(server).value();
    service::testing::SetServerBackendFactory(
        [this](const service::EmbeddedQueueOptions& queue) { return MakeBackend(queue); });
  }

  void TearDown() override {
    service::testing::SetServerBackendFactory(nullptr);
    server_.reset();
  }

 private:
  service::ServiceBackend MakeBackend(const service::EmbeddedQueueOptions& queue) {
    {
      redis::RedisConnection connection(server_->Config());
      auto flushed = connection.Call({"FLUSHALL"});
      EXPECT_TRUE(flushed.ok()) << flushed.status().ToString();
    }
    redis::RedisBackendOptions options;
    options.redis = server_->Config();
    options.queue.max_depth = queue.max_depth;
    options.queue.visibility_timeout = queue.visibility_timeout;
    options.queue.max_dead_letters = queue.max_dead_letters;
    options.queue.block_slice = std::chrono::milliseconds(50);
    auto backend = redis::CreateRedisBackend(options);
    if (!backend.ok()) {
      ADD_FAILURE() << "redis backend: " << backend.status().ToString();
      return service::NewEmbeddedBackend(queue, {});  // the test fails, but does not crash
    }
    return std::move(backend).value();
  }

  std::unique_ptr<RedisServer> server_;
};

[[maybe_unused]] ::testing::Environment* const kRedisBackend =
    ::testing::AddGlobalTestEnvironment(new RedisBackendEnvironment);

}  // namespace
}  // namespace sgalign::testing

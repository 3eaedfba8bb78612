#include "service/redis/redis_connection.h"

#include <atomic>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "service/redis/redis_connection_pool.h"
#include "service/redis/redis_script.h"
#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::redis {
namespace {

using sgalign::testing::RedisServerTest;

TEST_F(RedisServerTest, CommandArgumentsAreBinarySafe) {
  RedisConnection connection(server_->Config());
  const std::string value("points\0with\0zeros\n\r", 19);
  ASSERT_TRUE(connection.Call({"SET", "blob", value}).ok());
  auto reply = connection.Call({"GET", "blob"});
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ(reply->AsString(), value);
}

TEST_F(RedisServerTest, ErrorReplyIsAReplyForCommandAndAStatusForCall) {
  RedisConnection connection(server_->Config());
  ASSERT_TRUE(connection.Call({"SET", "text", "abc"}).ok());
  auto reply = connection.Command({"INCR", "text"});
  ASSERT_TRUE(reply.ok());
  EXPECT_TRUE(reply->is_error());
  EXPECT_EQ(reply->ErrorCode(), "ERR");

  auto call = connection.Call({"INCR", "text"});
  ASSERT_FALSE(call.ok());
  EXPECT_EQ(call.status().code(), StatusCode::kInternal);
  EXPECT_NE(call.status().message().find("INCR"), std::string::npos);
}

TEST_F(RedisServerTest, ConnectionReconnectsAfterRedisRestarts) {
  RedisConnection connection(server_->Config());
  ASSERT_TRUE(connection.Call({"SET", "job", "queued"}).ok());
  EXPECT_EQ(connection.connect_count(), 1);

  ASSERT_TRUE(server_->Restart().ok());

  auto reply = connection.Call({"GET", "job"});
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ(reply->AsString(), "queued");
  EXPECT_EQ(connection.connect_count(), 2);
}

TEST_F(RedisServerTest, CommandWaitsForARedisThatComesBack) {
  RedisConnection connection(server_->Config());
  ASSERT_TRUE(connection.Call({"SET", "k", "v"}).ok());
  ASSERT_TRUE(server_->Stop().ok());
  // The command retries with backoff on its own thread while the server comes back (the
  // server is started from this thread: it must outlive the child, see ChildProcess).
  StatusOr<RedisReply> reply = Internal("not run");
  std::thread reader([&] { reply = connection.Call({"GET", "k"}); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(server_->StartAgain().ok());
  reader.join();
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ(reply->AsString(), "v");
}

TEST_F(RedisServerTest, CommandFailsUnavailableOnceTheReconnectDeadlinePasses) {
  RedisConfig config = server_->Config();
  config.reconnect.deadline = std::chrono::milliseconds(100);
  RedisConnection connection(config);
  ASSERT_TRUE(connection.Call({"PING"}).ok());
  ASSERT_TRUE(server_->Kill().ok());
  auto reply = connection.Call({"PING"});
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(reply.status().message().find(std::to_string(server_->port())), std::string::npos);
}

TEST_F(RedisServerTest, WrongPasswordIsAConfigurationError) {
  RedisConfig config = server_->Config();
  config.endpoint.password = "not-configured";
  RedisConnection connection(config);
  auto reply = connection.Call({"PING"});
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.status().code(), StatusCode::kFailedPrecondition);
}

TEST_F(RedisServerTest, SelectedDatabaseIsolatesKeys) {
  RedisConfig config = server_->Config();
  config.endpoint.db = 2;
  RedisConnection db2(config);
  RedisConnection db0(server_->Config());
  ASSERT_TRUE(db2.Call({"SET", "only-in-2", "x"}).ok());
  auto reply = db0.Call({"EXISTS", "only-in-2"});
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply->AsInteger(), 0);
}

TEST_F(RedisServerTest, PoolGivesEachThreadItsOwnConnection) {
  RedisConfig config = server_->Config();
  config.max_connections = 3;
  RedisConnectionPool pool(config);
  constexpr int kThreads = 6;
  constexpr int kIncrements = 200;
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < kIncrements; ++i) {
        auto lease = pool.Acquire();
        if (!lease->Call({"INCR", "counter"}).ok()) ++failures;
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  auto lease = pool.Acquire();
  auto reply = lease->Call({"GET", "counter"});
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply->AsInteger(), kThreads * kIncrements);
  auto clients = lease->Call({"CLIENT", "LIST"});
  ASSERT_TRUE(clients.ok());
  const std::string list = *clients->AsString();
  EXPECT_LE(std::count(list.begin(), list.end(), '\n'), 3);
}

TEST_F(RedisServerTest, ScriptRunsAgainAfterRedisForgetsItsScriptCache) {
  RedisScript add_two("add_two", "return redis.call('INCRBY', KEYS[1], ARGV[1]) + 0");
  RedisConnection connection(server_->Config());
  auto first = add_two.Run(connection, {"n"}, {"2"});
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(first->AsInteger(), 2);

  ASSERT_TRUE(connection.Call({"SCRIPT", "FLUSH"}).ok());
  auto second = add_two.Run(connection, {"n"}, {"2"});
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ(second->AsInteger(), 4);
}

TEST_F(RedisServerTest, ScriptErrorCodesComeBackAsErrorReplies) {
  RedisScript refuse("refuse", "return redis.error_reply('QUEUE_FULL 10')");
  RedisConnection connection(server_->Config());
  auto reply = refuse.Run(connection, {}, {});
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ(reply->ErrorCode(), "QUEUE_FULL");
}

TEST_F(RedisServerTest, ScriptRuntimeErrorIsInternal) {
  RedisScript broken("broken", "return redis.call('NO_SUCH_COMMAND')");
  RedisConnection connection(server_->Config());
  auto reply = broken.Run(connection, {}, {});
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.status().code(), StatusCode::kInternal);
  EXPECT_NE(reply.status().message().find("broken"), std::string::npos);
}

}  // namespace
}  // namespace sgalign::redis

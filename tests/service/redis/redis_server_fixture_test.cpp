#include "tests/service/redis/redis_server_fixture.h"

#include <signal.h>

#include <gtest/gtest.h>

#include "service/redis/redis_connection.h"

namespace sgalign::testing {
namespace {

using redis::RedisConnection;

TEST_F(RedisServerTest, ServerAnswersPingOnItsLoopbackPort) {
  ASSERT_TRUE(server_->running());
  EXPECT_GT(server_->port(), 0);
  RedisConnection connection(server_->Config());
  auto reply = connection.Call({"PING"});
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ(reply->AsString(), "PONG");
}

TEST_F(RedisServerTest, ServerRunsWithAppendOnlyPersistence) {
  RedisConnection connection(server_->Config());
  auto reply = connection.Call({"CONFIG", "GET", "appendonly"});
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  ASSERT_EQ(reply->elements.size(), 2U);
  EXPECT_EQ(reply->elements[1].AsString(), "yes");
}

TEST_F(RedisServerTest, DataSurvivesARestartThroughTheAppendOnlyFile) {
  {
    RedisConnection connection(server_->Config());
    ASSERT_TRUE(connection.Call({"SET", "scene:kitchen", "payload"}).ok());
  }
  const pid_t first_pid = server_->pid();
  ASSERT_TRUE(server_->Restart().ok());
  EXPECT_NE(server_->pid(), first_pid);

  RedisConnection connection(server_->Config());
  auto reply = connection.Call({"GET", "scene:kitchen"});
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ(reply->AsString(), "payload");
}

TEST_F(RedisServerTest, StoppedServerNoLongerAnswers) {
  ASSERT_TRUE(server_->Stop().ok());
  EXPECT_FALSE(server_->running());
  redis::RedisConfig config = server_->Config();
  config.reconnect.deadline = std::chrono::milliseconds(0);
  RedisConnection connection(config);
  auto reply = connection.Command({"PING"});
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.status().code(), StatusCode::kUnavailable);
}

TEST(RedisServerFixtureTest, TwoServersGetDifferentPortsAndDirectories) {
  auto first = RedisServer::Start();
  auto second = RedisServer::Start();
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_NE((*first)->port(), (*second)->port());
  EXPECT_NE((*first)->data_dir(), (*second)->data_dir());
}

}  // namespace
}  // namespace sgalign::testing

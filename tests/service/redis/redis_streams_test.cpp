#include "service/redis/redis_streams.h"

#include <gtest/gtest.h>

#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::redis {
namespace {

using sgalign::testing::RedisServerTest;
using std::chrono::milliseconds;

class RedisStreamsTest : public RedisServerTest {
 protected:
  void SetUp() override {
    RedisServerTest::SetUp();
    connection_ = std::make_unique<RedisConnection>(server_->Config());
    ASSERT_TRUE(EnsureConsumerGroup(*connection_, "jobs", "workers").ok());
  }
  std::unique_ptr<RedisConnection> connection_;
};

TEST_F(RedisStreamsTest, CreatingTheGroupTwiceIsFine) {
  EXPECT_TRUE(EnsureConsumerGroup(*connection_, "jobs", "workers").ok());
}

TEST_F(RedisStreamsTest, EachEntryGoesToOneConsumerOfTheGroup) {
  ASSERT_TRUE(StreamAdd(*connection_, "jobs", {{"job_id", "a"}}).ok());
  ASSERT_TRUE(StreamAdd(*connection_, "jobs", {{"job_id", "b"}}).ok());
  auto first = StreamReadGroup(*connection_, "jobs", "workers", "w1", 1, milliseconds(0));
  auto second = StreamReadGroup(*connection_, "jobs", "workers", "w2", 5, milliseconds(0));
  auto third = StreamReadGroup(*connection_, "jobs", "workers", "w3", 5, milliseconds(0));
  ASSERT_TRUE(first.ok() && second.ok() && third.ok());
  ASSERT_EQ(first->size(), 1U);
  ASSERT_EQ(second->size(), 1U);
  EXPECT_TRUE(third->empty());
  EXPECT_EQ((*first)[0].Field("job_id"), "a");
  EXPECT_EQ((*second)[0].Field("job_id"), "b");
}

TEST_F(RedisStreamsTest, BlockingReadReturnsEmptyWhenNothingArrives) {
  auto entries = StreamReadGroup(*connection_, "jobs", "workers", "w1", 1, milliseconds(50));
  ASSERT_TRUE(entries.ok()) << entries.status().ToString();
  EXPECT_TRUE(entries->empty());
}

TEST_F(RedisStreamsTest, UnacknowledgedEntryStaysPendingUntilAck) {
  auto id = StreamAdd(*connection_, "jobs", {{"job_id", "a"}});
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(StreamReadGroup(*connection_, "jobs", "workers", "w1", 1, milliseconds(0)).ok());
  auto pending = StreamPendingEntry(*connection_, "jobs", "workers", *id);
  ASSERT_TRUE(pending.ok() && pending->has_value());
  EXPECT_EQ((*pending)->consumer, "w1");
  EXPECT_EQ((*pending)->delivery_count, 1);

  auto acked = StreamAck(*connection_, "jobs", "workers", {*id});
  ASSERT_TRUE(acked.ok());
  EXPECT_EQ(*acked, 1);
  auto again = StreamAck(*connection_, "jobs", "workers", {*id});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, 0);
  auto gone = StreamPendingEntry(*connection_, "jobs", "workers", *id);
  ASSERT_TRUE(gone.ok());
  EXPECT_FALSE(gone->has_value());
}

TEST_F(RedisStreamsTest, AutoClaimTakesOverAnIdleEntryAndCountsTheDelivery) {
  auto id = StreamAdd(*connection_, "jobs", {{"job_id", "a"}});
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(StreamReadGroup(*connection_, "jobs", "workers", "dead", 1, milliseconds(0)).ok());

  // An idle time far above this entry's: nothing to claim yet.
  auto early = StreamAutoClaim(*connection_, "jobs", "workers", "alive", milliseconds(60000),
                               "0-0", 10);
  ASSERT_TRUE(early.ok()) << early.status().ToString();
  EXPECT_TRUE(early->entries.empty());

  auto claimed = StreamAutoClaim(*connection_, "jobs", "workers", "alive", milliseconds(0),
                                 "0-0", 10);
  ASSERT_TRUE(claimed.ok()) << claimed.status().ToString();
  ASSERT_EQ(claimed->entries.size(), 1U);
  EXPECT_EQ(claimed->entries[0].id, *id);
  EXPECT_EQ(claimed->entries[0].Field("job_id"), "a");
  EXPECT_EQ(claimed->next_cursor, "0-0");

  auto pending = StreamPending(*connection_, "jobs", "workers", 10);
  ASSERT_TRUE(pending.ok());
  ASSERT_EQ(pending->size(), 1U);
  EXPECT_EQ((*pending)[0].consumer, "alive");
  EXPECT_EQ((*pending)[0].delivery_count, 2);
}

TEST_F(RedisStreamsTest, AutoClaimReportsPendingEntriesThatWereDeleted) {
  auto id = StreamAdd(*connection_, "jobs", {{"job_id", "a"}});
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(StreamReadGroup(*connection_, "jobs", "workers", "dead", 1, milliseconds(0)).ok());
  ASSERT_TRUE(connection_->Call({"XDEL", "jobs", *id}).ok());
  auto claimed = StreamAutoClaim(*connection_, "jobs", "workers", "alive", milliseconds(0),
                                 "0-0", 10);
  ASSERT_TRUE(claimed.ok()) << claimed.status().ToString();
  EXPECT_TRUE(claimed->entries.empty());
  ASSERT_EQ(claimed->deleted_ids.size(), 1U);
  EXPECT_EQ(claimed->deleted_ids[0], *id);
}

TEST_F(RedisStreamsTest, LengthAndRangeSeeEveryEntry) {
  for (const char* job : {"a", "b", "c"}) {
    ASSERT_TRUE(StreamAdd(*connection_, "jobs", {{"job_id", job}}).ok());
  }
  auto length = StreamLength(*connection_, "jobs");
  ASSERT_TRUE(length.ok());
  EXPECT_EQ(*length, 3);
  auto range = StreamRange(*connection_, "jobs", "-", "+", 10);
  ASSERT_TRUE(range.ok());
  ASSERT_EQ(range->size(), 3U);
  EXPECT_EQ((*range)[2].Field("job_id"), "c");
}

TEST_F(RedisStreamsTest, ConsumerGroupSurvivesARestart) {
  auto id = StreamAdd(*connection_, "jobs", {{"job_id", "a"}});
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(StreamReadGroup(*connection_, "jobs", "workers", "w1", 1, milliseconds(0)).ok());
  ASSERT_TRUE(server_->Restart().ok());
  auto pending = StreamPendingEntry(*connection_, "jobs", "workers", *id);
  ASSERT_TRUE(pending.ok()) << pending.status().ToString();
  ASSERT_TRUE(pending->has_value());
  EXPECT_EQ((*pending)->consumer, "w1");
}

}  // namespace
}  // namespace sgalign::redis

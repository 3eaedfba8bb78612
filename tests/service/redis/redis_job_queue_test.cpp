#include "service/redis/redis_job_queue.h"

#include <atomic>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "service/redis/redis_keys.h"
#include "service/redis/redis_streams.h"
#include "tests/service/redis/redis_server_fixture.h"

namespace sgalign::redis {
namespace {

using service::EnqueueOptions;
using service::JobQueue;
using service::QueueMessage;
using std::chrono::milliseconds;
using std::chrono::seconds;

class RedisJobQueueTest : public sgalign::testing::RedisServerTest {
 protected:
  void SetUp() override {
    RedisServerTest::SetUp();
    pool_ = std::make_shared<RedisConnectionPool>(server_->Config());
  }

  std::unique_ptr<JobQueue> MakeQueue(RedisQueueOptions options = {}) {
    options.block_slice = milliseconds(50);
    auto queue = CreateRedisJobQueue(pool_, options);
    EXPECT_TRUE(queue.ok()) << queue.status().ToString();
    return queue.ok() ? std::move(queue).value() : nullptr;
  }

  // Dequeues with a generous wait: the message is expected to come.
  static std::optional<QueueMessage> Take(JobQueue& queue, const std::string& consumer) {
    auto message = queue.Dequeue(consumer, seconds(20));
    EXPECT_TRUE(message.ok()) << message.status().ToString();
    return message.ok() ? *message : std::nullopt;
  }

  std::shared_ptr<RedisConnectionPool> pool_;
};

TEST_F(RedisJobQueueTest, EnqueuedMessageIsDeliveredToOneConsumerWithItsPayload) {
  auto queue = MakeQueue();
  const std::string payload("task\0bytes", 10);
  ASSERT_TRUE(queue->Enqueue("job-1", payload).ok());
  auto message = Take(*queue, "worker-a");
  ASSERT_TRUE(message.has_value());
  EXPECT_EQ(message->job_id, "job-1");
  EXPECT_EQ(message->payload, payload);
  EXPECT_EQ(message->delivery_count, 1);
  EXPECT_GT(message->enqueue_time.time_since_epoch().count(), 0);

  auto nothing = queue->Dequeue("worker-b", milliseconds(0));
  ASSERT_TRUE(nothing.ok());
  EXPECT_FALSE(nothing->has_value());
}

TEST_F(RedisJobQueueTest, BlockedDequeueReceivesAMessageEnqueuedLater) {
  auto queue = MakeQueue();
  std::optional<QueueMessage> received;
  std::thread consumer([&] { received = Take(*queue, "worker-a"); });
  std::this_thread::sleep_for(milliseconds(100));
  ASSERT_TRUE(queue->Enqueue("job-late", "p").ok());
  consumer.join();
  ASSERT_TRUE(received.has_value());
  EXPECT_EQ(received->job_id, "job-late");
}

TEST_F(RedisJobQueueTest, MessagesAreDeliveredInEnqueueOrder) {
  auto queue = MakeQueue();
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(queue->Enqueue(fmt::format("job-{}", i), "p").ok());
  for (int i = 0; i < 5; ++i) {
    auto message = Take(*queue, "worker-a");
    ASSERT_TRUE(message.has_value());
    EXPECT_EQ(message->job_id, fmt::format("job-{}", i));
  }
}

TEST_F(RedisJobQueueTest, FullQueueAnswersResourceExhaustedAndKeepsWhatItAccepted) {
  RedisQueueOptions options;
  options.max_depth = 3;
  auto queue = MakeQueue(options);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(queue->Enqueue(fmt::format("job-{}", i), "p").ok());
  Status refused = queue->Enqueue("job-3", "p");
  EXPECT_EQ(refused.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(refused.message().find("full"), std::string::npos);

  // Follow-up work of accepted jobs is never refused.
  EnqueueOptions follow_up;
  follow_up.exempt_from_limit = true;
  ASSERT_TRUE(queue->Enqueue("job-0", "pair", follow_up).ok());

  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->depth(), 4);
  std::set<std::string> seen;
  for (int i = 0; i < 4; ++i) {
    auto message = Take(*queue, "worker-a");
    ASSERT_TRUE(message.has_value());
    seen.insert(message->job_id + "/" + message->payload);
    ASSERT_TRUE(queue->Ack(*message).ok());
  }
  EXPECT_EQ(seen, (std::set<std::string>{"job-0/p", "job-1/p", "job-2/p", "job-0/pair"}));
  // Acked messages free their places.
  EXPECT_TRUE(queue->Enqueue("job-4", "p").ok());
}

TEST_F(RedisJobQueueTest, DepthLimitHoldsUnderConcurrentEnqueues) {
  RedisQueueOptions options;
  options.max_depth = 50;
  auto queue = MakeQueue(options);
  std::atomic<int> accepted{0};
  std::atomic<int> refused{0};
  std::atomic<int> other{0};
  std::vector<std::thread> front_ends;
  for (int t = 0; t < 6; ++t) {
    front_ends.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) {
        Status status = queue->Enqueue(fmt::format("job-{}-{}", t, i), "p");
        if (status.ok()) {
          ++accepted;
        } else if (status.code() == StatusCode::kResourceExhausted) {
          ++refused;
        } else {
          ++other;
        }
      }
    });
  }
  for (std::thread& thread : front_ends) thread.join();
  EXPECT_EQ(accepted.load(), 50);
  EXPECT_EQ(refused.load(), 70);
  EXPECT_EQ(other.load(), 0);
  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->ready, 50);
}

TEST_F(RedisJobQueueTest, UnackedMessageGoesToAnotherConsumerAfterTheVisibilityTimeout) {
  RedisQueueOptions options;
  options.visibility_timeout = milliseconds(200);
  auto queue = MakeQueue(options);
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto first = Take(*queue, "worker-dies");
  ASSERT_TRUE(first.has_value());
  // worker-dies never acks. worker-b gets the message once its visibility expired.
  auto second = Take(*queue, "worker-b");
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->job_id, "job-1");
  EXPECT_EQ(second->delivery_count, 2);
  EXPECT_NE(second->delivery_id, first->delivery_id);

  auto lease = pool_->Acquire();
  auto pending = StreamPending(*lease, RedisKeys(server_->Config().key_prefix).Queue(),
                               kConsumerGroup, 10);
  ASSERT_TRUE(pending.ok());
  ASSERT_EQ(pending->size(), 1U);
  EXPECT_EQ((*pending)[0].consumer, "worker-b");
}

TEST_F(RedisJobQueueTest, ReclaimFindsAnExpiredMessageBehindManyLiveOnes) {
  RedisQueueOptions options;
  options.visibility_timeout = milliseconds(300);
  auto queue = MakeQueue(options);
  ASSERT_TRUE(queue->Enqueue("job-stuck", "p").ok());
  auto stuck = Take(*queue, "worker-dies");
  ASSERT_TRUE(stuck.has_value());
  // 40 more messages in flight at a live worker that keeps touching them.
  std::vector<QueueMessage> live;
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE(queue->Enqueue(fmt::format("job-{}", i), "p").ok());
    auto message = Take(*queue, "worker-live");
    ASSERT_TRUE(message.has_value());
    live.push_back(*message);
  }
  std::optional<QueueMessage> reclaimed;
  for (int round = 0; round < 200 && !reclaimed; ++round) {
    for (const QueueMessage& message : live) ASSERT_TRUE(queue->Touch(message).ok());
    auto message = queue->Dequeue("worker-b", milliseconds(50));
    ASSERT_TRUE(message.ok());
    reclaimed = *message;
  }
  ASSERT_TRUE(reclaimed.has_value());
  EXPECT_EQ(reclaimed->job_id, "job-stuck");
}

TEST_F(RedisJobQueueTest, TouchRestartsTheVisibilityClock) {
  auto queue = MakeQueue();
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto message = Take(*queue, "worker-a");
  ASSERT_TRUE(message.has_value());
  std::this_thread::sleep_for(milliseconds(400));
  const std::string stream = RedisKeys(server_->Config().key_prefix).Queue();
  auto lease = pool_->Acquire();
  auto before = StreamPending(*lease, stream, kConsumerGroup, 1);
  ASSERT_TRUE(before.ok() && before->size() == 1U);
  EXPECT_GE((*before)[0].idle.count(), 400);

  ASSERT_TRUE(queue->Touch(*message).ok());
  auto after = StreamPending(*lease, stream, kConsumerGroup, 1);
  ASSERT_TRUE(after.ok() && after->size() == 1U);
  EXPECT_LT((*after)[0].idle.count(), 400);
  EXPECT_EQ((*after)[0].delivery_count, 1);
  EXPECT_EQ((*after)[0].consumer, "worker-a");
}

TEST_F(RedisJobQueueTest, ReleasedMessageComesBackWithTheNextDeliveryCount) {
  auto queue = MakeQueue();
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto first = Take(*queue, "worker-a");
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(queue->Release(*first, milliseconds(0)).ok());
  auto second = Take(*queue, "worker-b");
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->job_id, "job-1");
  EXPECT_EQ(second->delivery_count, 2);
  EXPECT_EQ(second->enqueue_time, first->enqueue_time);
}

TEST_F(RedisJobQueueTest, DelayedReleaseWaitsInTheDelayedSet) {
  auto queue = MakeQueue();
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto first = Take(*queue, "worker-a");
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(queue->Release(*first, milliseconds(300)).ok());
  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->delayed, 1);
  EXPECT_EQ(stats->in_flight, 0);
  EXPECT_EQ(stats->depth(), 1);
  auto again = Take(*queue, "worker-a");
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->delivery_count, 2);
}

TEST_F(RedisJobQueueTest, DelayedEnqueueCountsTowardsDepthAndArrivesLater) {
  RedisQueueOptions options;
  options.max_depth = 1;
  auto queue = MakeQueue(options);
  EnqueueOptions later;
  later.delay = milliseconds(200);
  ASSERT_TRUE(queue->Enqueue("job-1", "p", later).ok());
  EXPECT_EQ(queue->Enqueue("job-2", "p").code(), StatusCode::kResourceExhausted);
  auto message = Take(*queue, "worker-a");
  ASSERT_TRUE(message.has_value());
  EXPECT_EQ(message->job_id, "job-1");
}

TEST_F(RedisJobQueueTest, AckRemovesTheMessageForGoodAndASecondAckIsHarmless) {
  auto queue = MakeQueue();
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto message = Take(*queue, "worker-a");
  ASSERT_TRUE(message.has_value());
  ASSERT_TRUE(queue->Ack(*message).ok());
  EXPECT_EQ(queue->Ack(*message).code(), StatusCode::kNotFound);
  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->depth(), 0);
  EXPECT_EQ(stats->dead_lettered, 0);
}

TEST_F(RedisJobQueueTest, StaleDeliveryCannotReleaseTouchOrDeadLetter) {
  RedisQueueOptions options;
  options.visibility_timeout = milliseconds(150);
  auto queue = MakeQueue(options);
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto stale = Take(*queue, "worker-slow");
  ASSERT_TRUE(stale.has_value());
  auto current = Take(*queue, "worker-b");
  ASSERT_TRUE(current.has_value());

  EXPECT_EQ(queue->Release(*stale, milliseconds(0)).code(), StatusCode::kNotFound);
  EXPECT_EQ(queue->Touch(*stale).code(), StatusCode::kNotFound);
  EXPECT_EQ(queue->DeadLetter(*stale, Internal("boom")).code(), StatusCode::kNotFound);
  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->in_flight, 1);
  EXPECT_EQ(stats->dead_lettered, 0);
  // The current delivery is unaffected.
  EXPECT_TRUE(queue->Touch(*current).ok());
  EXPECT_TRUE(queue->Ack(*current).ok());
}

TEST_F(RedisJobQueueTest, AnyDeliveryMayAckBecauseTheResultIsStored) {
  RedisQueueOptions options;
  options.visibility_timeout = milliseconds(150);
  auto queue = MakeQueue(options);
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto stale = Take(*queue, "worker-slow");
  ASSERT_TRUE(stale.has_value());
  auto current = Take(*queue, "worker-b");
  ASSERT_TRUE(current.has_value());
  ASSERT_TRUE(queue->Ack(*stale).ok());
  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->depth(), 0);
  EXPECT_EQ(queue->Release(*current, milliseconds(0)).code(), StatusCode::kNotFound);
}

TEST_F(RedisJobQueueTest, DeadLetterKeepsThePayloadAndReasonNewestFirst) {
  auto queue = MakeQueue();
  for (const char* job : {"job-1", "job-2"}) {
    ASSERT_TRUE(queue->Enqueue(job, std::string("payload-") + job).ok());
    auto message = Take(*queue, "worker-a");
    ASSERT_TRUE(message.has_value());
    ASSERT_TRUE(queue->DeadLetter(*message, Status(StatusCode::kAborted,
                                                   std::string("gave up on ") + job)).ok());
  }
  auto letters = queue->ListDeadLetters(10);
  ASSERT_TRUE(letters.ok()) << letters.status().ToString();
  ASSERT_EQ(letters->size(), 2U);
  EXPECT_EQ((*letters)[0].message.job_id, "job-2");
  EXPECT_EQ((*letters)[0].message.payload, "payload-job-2");
  EXPECT_EQ((*letters)[0].message.delivery_count, 1);
  EXPECT_EQ((*letters)[0].reason.code(), StatusCode::kAborted);
  EXPECT_EQ((*letters)[0].reason.message(), "gave up on job-2");
  EXPECT_EQ((*letters)[1].message.job_id, "job-1");
  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->dead_lettered, 2);
  EXPECT_EQ(stats->depth(), 0);
}

TEST_F(RedisJobQueueTest, DeadLetterStreamIsCappedAtItsLimit) {
  RedisQueueOptions options;
  options.max_dead_letters = 3;
  auto queue = MakeQueue(options);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(queue->Enqueue(fmt::format("job-{}", i), "p").ok());
    auto message = Take(*queue, "worker-a");
    ASSERT_TRUE(message.has_value());
    ASSERT_TRUE(queue->DeadLetter(*message, Internal("failed")).ok());
  }
  auto letters = queue->ListDeadLetters(10);
  ASSERT_TRUE(letters.ok());
  ASSERT_EQ(letters->size(), 3U);
  EXPECT_EQ((*letters)[0].message.job_id, "job-4");
  EXPECT_EQ((*letters)[2].message.job_id, "job-2");
}

TEST_F(RedisJobQueueTest, ShutdownWakesABlockedDequeueAndRefusesNewWork) {
  auto queue = MakeQueue();
  StatusOr<std::optional<QueueMessage>> result = Internal("not run");
  std::thread consumer([&] { result = queue->Dequeue("worker-a", seconds(60)); });
  std::this_thread::sleep_for(milliseconds(100));
  queue->Shutdown();
  consumer.join();
  ASSERT_TRUE(result.ok());
  EXPECT_FALSE(result->has_value());
  EXPECT_EQ(queue->Enqueue("job-1", "p").code(), StatusCode::kUnavailable);
}

TEST_F(RedisJobQueueTest, InFlightMessageCanStillBeAckedAfterShutdown) {
  auto queue = MakeQueue();
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto message = Take(*queue, "worker-a");
  ASSERT_TRUE(message.has_value());
  queue->Shutdown();
  EXPECT_TRUE(queue->Ack(*message).ok());
}

TEST_F(RedisJobQueueTest, QueuedAndInFlightMessagesSurviveARedisRestart) {
  auto queue = MakeQueue();
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(queue->Enqueue(fmt::format("job-{}", i), "p").ok());
  auto in_flight = Take(*queue, "worker-a");
  ASSERT_TRUE(in_flight.has_value());

  ASSERT_TRUE(server_->Restart().ok());

  auto stats = queue->Stats();
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  EXPECT_EQ(stats->ready, 9);
  EXPECT_EQ(stats->in_flight, 1);
  ASSERT_TRUE(queue->Ack(*in_flight).ok());
  std::set<std::string> seen;
  for (int i = 1; i < 10; ++i) {
    auto message = Take(*queue, "worker-a");
    ASSERT_TRUE(message.has_value());
    seen.insert(message->job_id);
    ASSERT_TRUE(queue->Ack(*message).ok());
  }
  EXPECT_EQ(seen.size(), 9U);
}

TEST_F(RedisJobQueueTest, BlockedDequeueRidesOutARedisRestart) {
  auto queue = MakeQueue();
  ASSERT_TRUE(server_->Stop().ok());
  std::optional<QueueMessage> received;
  std::thread consumer([&] { received = Take(*queue, "worker-a"); });
  std::this_thread::sleep_for(milliseconds(200));
  ASSERT_TRUE(server_->StartAgain().ok());
  ASSERT_TRUE(queue->Enqueue("job-after-restart", "p").ok());
  consumer.join();
  ASSERT_TRUE(received.has_value());
  EXPECT_EQ(received->job_id, "job-after-restart");
}

TEST_F(RedisJobQueueTest, LostConsumerGroupIsCreatedAgain) {
  auto queue = MakeQueue();
  {
    auto lease = pool_->Acquire();
    ASSERT_TRUE(lease->Call({"FLUSHALL"}).ok());
  }
  ASSERT_TRUE(queue->Enqueue("job-1", "p").ok());
  auto message = Take(*queue, "worker-a");
  ASSERT_TRUE(message.has_value());
  EXPECT_EQ(message->job_id, "job-1");
}

TEST_F(RedisJobQueueTest, ForeignDeliveryIdIsInvalidArgument) {
  auto queue = MakeQueue();
  QueueMessage message;
  message.delivery_id = "17-3";
  EXPECT_EQ(queue->Ack(message).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(queue->Release(message, milliseconds(0)).code(), StatusCode::kInvalidArgument);
}

TEST_F(RedisJobQueueTest, BlockSliceAboveTheCommandTimeoutIsRejected) {
  RedisQueueOptions options;
  options.block_slice = server_->Config().command_timeout;
  auto queue = CreateRedisJobQueue(pool_, options);
  ASSERT_FALSE(queue.ok());
  EXPECT_EQ(queue.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign::redis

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

EnqueueOptions InLane(service::QueueLane lane, bool exempt = false) {
  EnqueueOptions options;
  options.lane = lane;
  options.exempt_from_limit = exempt;
  return options;
}

constexpr auto kPriority = service::QueueLane::kPriority;
constexpr auto kBulk = service::QueueLane::kBulk;

TEST_F(RedisJobQueueTest, FollowUpsPastTheBulkDepthNeverRefuseASmallJob) {
  RedisQueueOptions options;
  options.max_depth = 2;
  auto queue = MakeQueue(options);
  ASSERT_TRUE(queue->Enqueue("mosaic-1", "mosaic", InLane(kBulk)).ok());
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(queue->Enqueue("mosaic-1", fmt::format("pair-{}", i), InLane(kBulk, true)).ok());
  }
  // The bulk lane is past its budget: a new mosaic is refused, a small job is not.
  Status mosaic = queue->Enqueue("mosaic-2", "mosaic", InLane(kBulk));
  EXPECT_EQ(mosaic.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(mosaic.message().find("bulk"), std::string::npos) << mosaic.message();
  ASSERT_TRUE(queue->Enqueue("align-1", "align", InLane(kPriority)).ok());
  ASSERT_TRUE(queue->Enqueue("align-2", "align", InLane(kPriority)).ok());
  // ... and the small job is delivered before the waiting pairs.
  auto first = Take(*queue, "worker-a");
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->job_id, "align-1");
  EXPECT_EQ(queue->Stats()->depth(), 8);
}

TEST_F(RedisJobQueueTest, ThePriorityLaneHasTheDepthBudgetItIsGiven) {
  RedisQueueOptions options;
  options.max_depth = 100;
  options.max_priority_depth = 2;
  auto queue = MakeQueue(options);
  ASSERT_TRUE(queue->Enqueue("align-1", "a", InLane(kPriority)).ok());
  ASSERT_TRUE(queue->Enqueue("align-2", "a", InLane(kPriority)).ok());
  Status refused = queue->Enqueue("align-3", "a", InLane(kPriority));
  EXPECT_EQ(refused.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(refused.message().find("limit 2"), std::string::npos) << refused.message();
  ASSERT_TRUE(queue->Enqueue("mosaic-1", "m", InLane(kBulk)).ok());
  // A delivered priority task still counts until it is acked; the ack frees its place.
  auto taken = Take(*queue, "worker-a");
  ASSERT_TRUE(taken.has_value());
  EXPECT_EQ(queue->Enqueue("align-3", "a", InLane(kPriority)).code(),
            StatusCode::kResourceExhausted);
  ASSERT_TRUE(queue->Ack(*taken).ok());
  EXPECT_TRUE(queue->Enqueue("align-3", "a", InLane(kPriority)).ok());
}

TEST_F(RedisJobQueueTest, SmallJobsJumpTheBulkLaneWhichStillGetsItsTurn) {
  auto queue = MakeQueue();
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE(queue->Enqueue(fmt::format("pair-{}", i), "p", InLane(kBulk, true)).ok());
  }
  for (int i = 1; i <= 10; ++i) {
    ASSERT_TRUE(queue->Enqueue(fmt::format("align-{}", i), "a", InLane(kPriority)).ok());
  }
  std::vector<std::string> order;
  for (int i = 0; i < 13; ++i) {
    auto message = Take(*queue, "worker-a");
    ASSERT_TRUE(message.has_value());
    order.push_back(message->job_id);
    ASSERT_TRUE(queue->Ack(*message).ok());
  }
  EXPECT_EQ(order, (std::vector<std::string>{"align-1", "align-2", "align-3", "align-4", "pair-1",
                                             "align-5", "align-6", "align-7", "align-8", "pair-2",
                                             "align-9", "align-10", "pair-3"}));
}

TEST_F(RedisJobQueueTest, ReleasedAndReclaimedTasksKeepTheirLane) {
  RedisQueueOptions options;
  options.visibility_timeout = milliseconds(200);
  auto queue = MakeQueue(options);
  const RedisKeys keys(server_->Config().key_prefix);
  const auto length = [&](const std::string& stream) {
    auto lease = pool_->Acquire();
    auto n = StreamLength(*lease, stream);
    return n.ok() ? *n : -1;
  };
  ASSERT_TRUE(queue->Enqueue("align-1", "a", InLane(kPriority)).ok());
  auto first = Take(*queue, "worker-a");
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(queue->Release(*first, milliseconds(0)).ok());
  EXPECT_EQ(length(keys.PriorityQueue()), 1);
  EXPECT_EQ(length(keys.Queue()), 0);
  ASSERT_TRUE(queue->Enqueue("mosaic-1", "m", InLane(kBulk)).ok());
  auto released = Take(*queue, "worker-a");
  ASSERT_TRUE(released.has_value());
  EXPECT_EQ(released->job_id, "align-1");
  EXPECT_EQ(released->delivery_count, 2);
  auto bulk = Take(*queue, "worker-b");
  ASSERT_TRUE(bulk.has_value());
  EXPECT_EQ(bulk->job_id, "mosaic-1");
  ASSERT_TRUE(queue->Ack(*bulk).ok());
  // Never acked: reclaimed after the visibility timeout, from the priority stream again.
  auto reclaimed = Take(*queue, "worker-b");
  ASSERT_TRUE(reclaimed.has_value());
  EXPECT_EQ(reclaimed->job_id, "align-1");
  EXPECT_EQ(reclaimed->delivery_count, 3);
  EXPECT_EQ(length(keys.PriorityQueue()), 1);
  // A delayed release waits in the priority lane's delayed set.
  ASSERT_TRUE(queue->Release(*reclaimed, milliseconds(100)).ok());
  {
    auto lease = pool_->Acquire();
    EXPECT_EQ(lease->Call({"ZCARD", keys.PriorityQueueDelayed()})->AsInteger(), 1);
  }
  auto later = Take(*queue, "worker-b");
  ASSERT_TRUE(later.has_value());
  EXPECT_EQ(later->job_id, "align-1");
  ASSERT_TRUE(queue->Ack(*later).ok());
  EXPECT_EQ(length(keys.Queue()), 0);
  EXPECT_EQ(queue->Stats()->depth(), 0);
}

// Data written before lanes: a message hash without lane fields, its entry in P queue (the
// bulk stream now), and delivery ids without a lane part.
TEST_F(RedisJobQueueTest, ATaskInTheSingleStreamOfBeforeLanesIsStillConsumedInItsKindsLane) {
  auto queue = MakeQueue();
  const RedisKeys keys(server_->Config().key_prefix);
  {
    auto lease = pool_->Acquire();
    ASSERT_TRUE(lease->Call({"HSET", keys.Job("old-align"), "kind", "1", "state", "1"}).ok());
    for (const std::string mid : {"old-mid-1", "old-mid-2"}) {
      const std::string job = mid == "old-mid-1" ? "old-align" : "old-unknown";
      ASSERT_TRUE(lease
                      ->Call({"HSET", keys.QueueMessage(mid), "job_id", job, "payload", "old",
                              "enqueue_ms", "1", "deliveries", "0", "entry", ""})
                      .ok());
      auto entry = StreamAdd(*lease, keys.Queue(), {{"mid", mid}});
      ASSERT_TRUE(entry.ok());
      ASSERT_TRUE(lease->Call({"HSET", keys.QueueMessage(mid), "entry", *entry}).ok());
    }
  }
  auto align = Take(*queue, "worker-a");
  ASSERT_TRUE(align.has_value());
  EXPECT_EQ(align->job_id, "old-align");
  EXPECT_EQ(align->payload, "old");
  // Handed back, the align task goes to the priority lane, its kind's.
  ASSERT_TRUE(queue->Release(*align, milliseconds(0)).ok());
  {
    auto lease = pool_->Acquire();
    auto n = StreamLength(*lease, keys.PriorityQueue());
    ASSERT_TRUE(n.ok());
    EXPECT_EQ(*n, 1);
  }
  auto again = Take(*queue, "worker-a");
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->job_id, "old-align");
  ASSERT_TRUE(queue->Ack(*again).ok());
  // A job the queue knows nothing about stays bulk; a delivery id of the old form still acks.
  auto unknown = Take(*queue, "worker-a");
  ASSERT_TRUE(unknown.has_value());
  EXPECT_EQ(unknown->job_id, "old-unknown");
  QueueMessage old_form = *unknown;
  old_form.delivery_id = old_form.delivery_id.substr(0, old_form.delivery_id.rfind('/'));
  ASSERT_TRUE(queue->Ack(old_form).ok());
  EXPECT_EQ(queue->Stats()->depth(), 0);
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

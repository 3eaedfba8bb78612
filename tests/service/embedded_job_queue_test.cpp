#include "service/queue/embedded_job_queue.h"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

namespace sgalign::service {
namespace {

using std::chrono::milliseconds;

// A clock the test moves by hand.
struct FakeClock {
  std::atomic<std::int64_t> ms{0};
  std::chrono::steady_clock::time_point Now() const {
    return std::chrono::steady_clock::time_point(milliseconds(ms.load()));
  }
};

std::unique_ptr<JobQueue> QueueWith(FakeClock* clock, std::int64_t max_depth = 100) {
  EmbeddedQueueOptions options;
  options.max_depth = max_depth;
  options.visibility_timeout = milliseconds(1000);
  options.now = [clock] { return clock->Now(); };
  return NewEmbeddedJobQueue(options);
}

QueueMessage Take(JobQueue& queue) {
  auto m = queue.Dequeue("worker-a", milliseconds(0));
  EXPECT_TRUE(m.ok());
  EXPECT_TRUE(m->has_value());
  return m->value_or(QueueMessage{});
}

TEST(EmbeddedJobQueue, DeliversInOrderAndAckRemoves) {
  FakeClock clock;
  auto queue = QueueWith(&clock);
  ASSERT_TRUE(queue->Enqueue("job-1", "one").ok());
  ASSERT_TRUE(queue->Enqueue("job-2", "two").ok());
  QueueMessage first = Take(*queue);
  EXPECT_EQ(first.payload, "one");
  EXPECT_EQ(first.job_id, "job-1");
  EXPECT_EQ(first.delivery_count, 1);
  ASSERT_TRUE(queue->Ack(first).ok());
  EXPECT_EQ(Take(*queue).payload, "two");
  EXPECT_EQ(queue->Stats()->depth(), 1);  // "two" is in flight until acked
}

TEST(EmbeddedJobQueue, UnackedMessageIsRedeliveredAfterVisibilityTimeout) {
  FakeClock clock;
  auto queue = QueueWith(&clock);
  ASSERT_TRUE(queue->Enqueue("job-1", "work").ok());
  QueueMessage first = Take(*queue);
  EXPECT_FALSE(queue->Dequeue("worker-b", milliseconds(0))->has_value());  // invisible
  clock.ms += 1001;                                                        // worker-a died
  QueueMessage again = Take(*queue);
  EXPECT_EQ(again.payload, "work");
  EXPECT_EQ(again.delivery_count, 2);
  // The stale delivery can no longer touch or release it, but its ack would be harmless.
  EXPECT_EQ(queue->Touch(first).code(), StatusCode::kNotFound);
  EXPECT_EQ(queue->Release(first, milliseconds(0)).code(), StatusCode::kNotFound);
  ASSERT_TRUE(queue->Ack(again).ok());
  EXPECT_EQ(queue->Stats()->depth(), 0);
}

TEST(EmbeddedJobQueue, TouchKeepsAMessageInvisible) {
  FakeClock clock;
  auto queue = QueueWith(&clock);
  ASSERT_TRUE(queue->Enqueue("job-1", "long").ok());
  QueueMessage m = Take(*queue);
  clock.ms += 800;
  ASSERT_TRUE(queue->Touch(m).ok());
  clock.ms += 800;  // 1600 ms after delivery, 800 after the touch
  EXPECT_FALSE(queue->Dequeue("worker-b", milliseconds(0))->has_value());
}

TEST(EmbeddedJobQueue, ReleaseWithDelayRedeliversLaterWithHigherCount) {
  FakeClock clock;
  auto queue = QueueWith(&clock);
  ASSERT_TRUE(queue->Enqueue("job-1", "retry me").ok());
  ASSERT_TRUE(queue->Release(Take(*queue), milliseconds(500)).ok());
  EXPECT_EQ(queue->Stats()->delayed, 1);
  EXPECT_FALSE(queue->Dequeue("worker-a", milliseconds(0))->has_value());
  clock.ms += 500;
  EXPECT_EQ(Take(*queue).delivery_count, 2);
}

TEST(EmbeddedJobQueue, FullQueueRefusesNewWorkButNotFollowUps) {
  FakeClock clock;
  auto queue = QueueWith(&clock, 2);
  ASSERT_TRUE(queue->Enqueue("job-1", "a").ok());
  ASSERT_TRUE(queue->Enqueue("job-2", "b").ok());
  Status full = queue->Enqueue("job-3", "c");
  EXPECT_EQ(full.code(), StatusCode::kResourceExhausted);
  EnqueueOptions follow_up;
  follow_up.exempt_from_limit = true;
  EXPECT_TRUE(queue->Enqueue("job-1", "pair", follow_up).ok());
  EXPECT_EQ(queue->Stats()->depth(), 3);
  // What was accepted is all still there.
  EXPECT_EQ(Take(*queue).payload, "a");
  EXPECT_EQ(Take(*queue).payload, "b");
  EXPECT_EQ(Take(*queue).payload, "pair");
}

TEST(EmbeddedJobQueue, DeadLetterRemovesAndKeepsTheReason) {
  FakeClock clock;
  auto queue = QueueWith(&clock);
  ASSERT_TRUE(queue->Enqueue("job-9", "poison").ok());
  ASSERT_TRUE(queue->DeadLetter(Take(*queue), DataLoss("corrupt payload")).ok());
  auto stats = queue->Stats();
  EXPECT_EQ(stats->depth(), 0);
  EXPECT_EQ(stats->dead_lettered, 1);
  auto letters = queue->ListDeadLetters(10);
  ASSERT_EQ(letters->size(), 1U);
  EXPECT_EQ((*letters)[0].message.job_id, "job-9");
  EXPECT_EQ((*letters)[0].reason.code(), StatusCode::kDataLoss);
}

TEST(EmbeddedJobQueue, ShutdownWakesABlockedConsumer) {
  auto queue = NewEmbeddedJobQueue();
  std::atomic<bool> returned{false};
  std::thread consumer([&] {
    auto m = queue->Dequeue("worker-a", milliseconds(60'000));
    EXPECT_TRUE(m.ok());
    EXPECT_FALSE(m->has_value());
    returned = true;
  });
  queue->Shutdown();
  consumer.join();
  EXPECT_TRUE(returned);
  EXPECT_EQ(queue->Enqueue("job-1", "late").code(), StatusCode::kUnavailable);
}

TEST(EmbeddedJobQueue, BlockedConsumerGetsAMessageEnqueuedLater) {
  auto queue = NewEmbeddedJobQueue();
  std::string got;
  std::thread consumer([&] {
    auto m = queue->Dequeue("worker-a", milliseconds(60'000));
    if (m.ok() && m->has_value()) got = (*m)->payload;
  });
  ASSERT_TRUE(queue->Enqueue("job-1", "hello").ok());
  consumer.join();
  EXPECT_EQ(got, "hello");
}

EnqueueOptions InLane(QueueLane lane, bool exempt = false) {
  EnqueueOptions options;
  options.lane = lane;
  options.exempt_from_limit = exempt;
  return options;
}

// A mosaic's follow-up tasks (exempt, bulk lane) far past the depth: new bulk work is refused,
// a small job is not.
TEST(EmbeddedJobQueue, FollowUpsPastTheBulkDepthNeverRefuseASmallJob) {
  FakeClock clock;
  auto queue = QueueWith(&clock, /*max_depth=*/3);
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(queue->Enqueue("mosaic", "pair", InLane(QueueLane::kBulk, true)).ok());
  }
  EXPECT_EQ(queue->Enqueue("mosaic-2", "first", InLane(QueueLane::kBulk)).code(),
            StatusCode::kResourceExhausted);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(
        queue->Enqueue("align-" + std::to_string(i), "a", InLane(QueueLane::kPriority)).ok());
  }
  // The small-job lane has its own budget (max_depth unless set).
  EXPECT_EQ(queue->Enqueue("align-3", "a", InLane(QueueLane::kPriority)).code(),
            StatusCode::kResourceExhausted);
  EXPECT_EQ(queue->Stats()->depth(), 13);
}

TEST(EmbeddedJobQueue, ThePriorityLaneHasTheDepthBudgetItIsGiven) {
  EmbeddedQueueOptions options;
  options.max_depth = 1;
  options.max_priority_depth = 2;
  auto queue = NewEmbeddedJobQueue(options);
  EXPECT_TRUE(queue->Enqueue("a1", "a", InLane(QueueLane::kPriority)).ok());
  EXPECT_TRUE(queue->Enqueue("a2", "a", InLane(QueueLane::kPriority)).ok());
  EXPECT_EQ(queue->Enqueue("a3", "a", InLane(QueueLane::kPriority)).code(),
            StatusCode::kResourceExhausted);
  EXPECT_TRUE(queue->Enqueue("m1", "m", InLane(QueueLane::kBulk)).ok());
}

// A small job enqueued behind 50 bulk tasks is the next delivery; and while both lanes wait,
// every kPriorityBurst + 1 deliveries include a bulk one.
TEST(EmbeddedJobQueue, SmallJobsJumpTheBulkLaneWhichStillGetsItsTurn) {
  FakeClock clock;
  auto queue = QueueWith(&clock, /*max_depth=*/100);
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(queue->Enqueue("mosaic", "pair", InLane(QueueLane::kBulk, true)).ok());
  }
  ASSERT_TRUE(queue->Enqueue("align", "small", InLane(QueueLane::kPriority)).ok());
  EXPECT_EQ(Take(*queue).payload, "small");

  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(queue->Enqueue("align", "small", InLane(QueueLane::kPriority)).ok());
  }
  std::string order;
  for (int i = 0; i < 2 * (kPriorityBurst + 1); ++i) {
    order += Take(*queue).payload == "small" ? 's' : 'b';
  }
  // The small delivery above was the first of a burst of kPriorityBurst (4).
  EXPECT_EQ(order, "sssbssssbs") << "kPriorityBurst " << kPriorityBurst;
}

// A released small job comes back in its own lane, ahead of the bulk.
TEST(EmbeddedJobQueue, AReleasedSmallJobKeepsItsLane) {
  FakeClock clock;
  auto queue = QueueWith(&clock);
  ASSERT_TRUE(queue->Enqueue("align", "small", InLane(QueueLane::kPriority)).ok());
  const QueueMessage first = Take(*queue);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(queue->Enqueue("mosaic", "pair", InLane(QueueLane::kBulk, true)).ok());
  }
  ASSERT_TRUE(queue->Release(first, milliseconds(0)).ok());
  EXPECT_EQ(Take(*queue).payload, "small");
}

}  // namespace
}  // namespace sgalign::service

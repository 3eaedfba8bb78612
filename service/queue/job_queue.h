// JobQueue: the work queue between the front end and the workers. One interface, two backends:
// the embedded in-process queue (embedded_job_queue.h, the default) and Redis Streams
// (service/redis/). Everything above this interface (front end, worker loop) is backend-agnostic.
//
// Contract every backend implements:
// - Payloads are opaque bytes (a serialized sgalign.internal.Task); the queue never parses them.
// - At-least-once delivery. Dequeue() hands a message to one consumer and makes it invisible to
//   the others for the visibility timeout. The consumer Ack()s it only after the job's result is
//   stored. A message that is not acked within the visibility timeout (its consumer died or
//   hung) becomes deliverable again, to any consumer; Touch() extends the timeout for a long job.
//   A message may therefore be processed more than once: consumers write results idempotently
//   (JobStore::Finish, JobStore::PutPartResult).
// - delivery_count counts deliveries of a message: 1 on the first, +1 on every redelivery after
//   a visibility timeout or a Release(). The queue itself never drops a message for having been
//   delivered too often: the consumer (worker_loop.h) decides on bounded retries and moves the
//   message to the dead-letter list with DeadLetter().
// - Bounded depth: depth = messages enqueued and neither acked nor dead-lettered (ready, delayed
//   and in flight). Enqueue() fails with RESOURCE_EXHAUSTED when depth >= max_depth, unless the
//   message is a follow-up of an already accepted job (EnqueueOptions::exempt_from_limit): what
//   the service accepted is never dropped.
// - Lanes (both backends): small jobs (align, overlap, register, localize,
//   the synchronous calls) go in the priority lane, everything else (mosaics and their pair and
//   combine tasks) in the bulk lane. Each lane has its own depth budget, so a mosaic's follow-ups
//   fill the bulk budget only and never refuse a small job; and Dequeue() takes from the
//   priority lane first, but at least one bulk message every kPriorityBurst deliveries when
//   both lanes wait, so neither starves.
// - Ack(), Release(), DeadLetter() and Touch() of a message whose delivery has expired (it was
//   redelivered to someone else) or that was already acked are harmless: they return OK or
//   NOT_FOUND and change nothing that another consumer relies on.
// - Errors of the backend itself (Redis down) are UNAVAILABLE; callers retry them.
//
// Thread-safety: every method may be called concurrently from any thread. Dequeue() blocks for at
// most `wait`, or until Shutdown().
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "service/job_record.h"
#include "sgalign/core/status.h"

namespace sgalign::service {

struct QueueMessage {
  std::string delivery_id;  // backend id of the message (Redis: the stream entry id)
  std::string job_id;       // the job it belongs to (for logs and metrics; also in payload)
  std::string payload;      // opaque task bytes
  std::int32_t delivery_count = 1;
  WallTime enqueue_time{};  // when Enqueue() accepted it (queue wait = now - enqueue_time)
};

enum class QueueLane : int { kBulk = 0, kPriority = 1 };

// The lane of a job's tasks (see the contract above).
inline QueueLane LaneOf(JobKind kind) {
  return kind == JobKind::kMosaic ? QueueLane::kBulk : QueueLane::kPriority;
}

// Priority deliveries in a row before a waiting bulk message gets its turn.
inline constexpr int kPriorityBurst = 4;

struct EnqueueOptions {
  QueueLane lane = QueueLane::kBulk;
  // Follow-up work of an accepted job (mosaic pair and combine tasks): never refused for depth.
  bool exempt_from_limit = false;
  // Deliverable only after this delay (retry backoff). Counts towards depth meanwhile.
  std::chrono::milliseconds delay{0};
};

struct QueueStats {
  std::int64_t ready = 0;          // deliverable now
  std::int64_t delayed = 0;        // waiting for their delay
  std::int64_t in_flight = 0;      // delivered, not yet acked
  std::int64_t dead_lettered = 0;  // in the dead-letter list
  std::int64_t depth() const { return ready + delayed + in_flight; }
};

struct DeadLetter {
  QueueMessage message;
  Status reason;
  WallTime time{};
};

class JobQueue {
 public:
  virtual ~JobQueue() = default;
  JobQueue() = default;
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // Appends a message. RESOURCE_EXHAUSTED at max depth (see above); UNAVAILABLE after Shutdown().
  virtual Status Enqueue(const std::string& job_id, std::string payload,
                         const EnqueueOptions& options = {}) = 0;

  // Takes the next deliverable message for `consumer` (a stable worker id, used to find the
  // messages of a dead consumer), waiting up to `wait`. nullopt when none arrived in time or the
  // queue was shut down.
  virtual StatusOr<std::optional<QueueMessage>> Dequeue(const std::string& consumer,
                                                        std::chrono::milliseconds wait) = 0;

  // Done with the message: removes it for good.
  virtual Status Ack(const QueueMessage& message) = 0;

  // Hands the message back: deliverable again after `delay` (graceful shutdown, retry with
  // backoff). The next delivery reports delivery_count + 1.
  virtual Status Release(const QueueMessage& message, std::chrono::milliseconds delay) = 0;

  // Removes the message from the queue and keeps it, with the reason, in the dead-letter list.
  virtual Status DeadLetter(const QueueMessage& message, const Status& reason) = 0;

  // Restarts the message's visibility timeout (heartbeat of a long job).
  virtual Status Touch(const QueueMessage& message) = 0;

  virtual StatusOr<QueueStats> Stats() = 0;

  // Whether a message of `job_id` is in the queue (ready, delayed or in flight). For the
  // embedded orphan sweep (job_admission.h); backends that track tasks otherwise (Redis: the
  // job record names its task) answer UNIMPLEMENTED.
  virtual StatusOr<bool> HoldsTaskOf(const std::string& job_id) {
    (void)job_id;
    return Status(StatusCode::kUnimplemented, "this queue does not index tasks by job");
  }

  // The most recent dead letters, newest first, at most `limit`.
  virtual StatusOr<std::vector<sgalign::service::DeadLetter>> ListDeadLetters(int limit) = 0;

  // Wakes every blocked Dequeue() (they return nullopt) and refuses further Enqueue() and
  // Dequeue(). Messages in flight can still be acked or released. Idempotent.
  virtual void Shutdown() = 0;
};

}  // namespace sgalign::service

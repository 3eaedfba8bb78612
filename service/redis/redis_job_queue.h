// The Redis backend of JobQueue (service/queue/job_queue.h): one Redis Stream per lane (priority
// and bulk), each with the consumer group "workers". Start with docs/redis-backend.md for the
// data layout and failure semantics.
//
//   Enqueue     Lua: depth check of the message's lane (XLEN + ZCARD of its delayed set) and
//               XADD in one atomic step; RESOURCE_EXHAUSTED at the lane's budget (max_depth,
//               max_priority_depth) unless exempt_from_limit.
//   Dequeue     Lua: promote due delayed messages; then, from the priority lane first (the bulk
//               lane first after kPriorityBurst priority deliveries in a row), reclaim one whose
//               delivery outlived the visibility timeout (XAUTOCLAIM), else XREADGROUP a new
//               one; between tries a blocking XREAD on both streams waits for new entries in
//               slices of `block_slice`.
//   Ack         Lua: XACK + XDEL + drop the message (only after the result is stored).
//   Release     Lua: XACK + XDEL, then a new entry now or in the delayed set.
//   DeadLetter  Lua: XACK + XDEL, then XADD to the dead-letter stream (MAXLEN-capped).
//   Touch       Lua: XCLAIM ... JUSTID to the same holder: idle time reset, count kept.
//
// delivery_count is kept by the message itself (it survives Release, which starts a new stream
// entry) and counts every delivery, first read and every reclaim alike.
//
// Thread-safety: all methods may be called concurrently; each call leases one pooled
// connection (a blocking Dequeue holds its lease while it blocks, so the pool needs more
// connections than concurrent Dequeue callers). Every Redis operation is safe to repeat after a
// lost reply (see redis_connection.h); at worst a message is delivered once more.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "service/queue/job_queue.h"
#include "service/redis/redis_connection_pool.h"

namespace sgalign::redis {

struct RedisQueueOptions {
  std::int64_t max_depth = 10'000;  // the bulk lane's depth budget
  // The priority lane's depth budget (job_queue.h, lanes); unset: max_depth.
  std::optional<std::int64_t> max_priority_depth;
  std::chrono::milliseconds visibility_timeout{60'000};
  std::int64_t max_dead_letters = 10'000;  // the dead-letter stream is trimmed beyond this
  // Longest single blocking read. Shutdown(), due delayed messages and expired deliveries are
  // noticed within this time; must stay below RedisConfig::command_timeout.
  std::chrono::milliseconds block_slice{250};
};

// The depth budget of a lane.
inline std::int64_t LaneDepthLimit(const RedisQueueOptions& options, service::QueueLane lane) {
  return lane == service::QueueLane::kPriority
             ? options.max_priority_depth.value_or(options.max_depth)
             : options.max_depth;
}

// The RESOURCE_EXHAUSTED answer to a script's "QUEUE_FULL <depth>" error.
Status QueueFullStatus(const std::string& error, service::QueueLane lane, std::int64_t limit);

// Creates the consumer groups if needed (FAILED_PRECONDITION if the server predates Redis 6.2's
// XAUTOCLAIM; UNAVAILABLE if Redis cannot be reached within the reconnect deadline).
StatusOr<std::unique_ptr<service::JobQueue>> CreateRedisJobQueue(
    std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& options = {});

}  // namespace sgalign::redis

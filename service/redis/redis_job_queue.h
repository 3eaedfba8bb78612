// The Redis backend of JobQueue (service/queue/job_queue.h): a Redis Stream with one consumer
// group. Start with docs/redis-backend.md for the data layout and failure semantics.
//
//   Enqueue     Lua: depth check (XLEN + ZCARD delayed) and XADD in one atomic step;
//               RESOURCE_EXHAUSTED at max_depth unless exempt_from_limit.
//   Dequeue     Lua: promote due delayed messages, reclaim one whose delivery outlived the
//               visibility timeout (XAUTOCLAIM), else XREADGROUP a new one; between tries a
//               blocking XREADGROUP waits for new entries in slices of `block_slice`.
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

#include "service/queue/job_queue.h"
#include "service/redis/redis_connection_pool.h"

namespace sgalign::redis {

struct RedisQueueOptions {
  std::int64_t max_depth = 10'000;
  std::chrono::milliseconds visibility_timeout{60'000};
  std::int64_t max_dead_letters = 10'000;  // the dead-letter stream is trimmed beyond this
  // Longest single blocking read. Shutdown(), due delayed messages and expired deliveries are
  // noticed within this time; must stay below RedisConfig::command_timeout.
  std::chrono::milliseconds block_slice{250};
};

// Creates the consumer group if needed (FAILED_PRECONDITION if the server predates Redis 6.2's
// XAUTOCLAIM; UNAVAILABLE if Redis cannot be reached within the reconnect deadline).
StatusOr<std::unique_ptr<service::JobQueue>> CreateRedisJobQueue(
    std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& options = {});

}  // namespace sgalign::redis

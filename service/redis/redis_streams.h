// Typed calls for Redis Streams with a consumer group: the transport of the Redis job queue.
//
// At-least-once delivery: XREADGROUP hands an entry to one consumer and records it in the
// group's pending-entries list (PEL) until XACK; an entry whose consumer died stays pending and
// is taken over by another consumer with XAUTOCLAIM once it has been idle longer than the
// visibility timeout. Each delivery (read or claim) increments the entry's delivery count,
// which bounds retries.
//
// Thread-safety: free functions over the caller's connection (see RedisConnection).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "service/redis/redis_connection.h"

namespace sgalign::redis {

struct StreamEntry {
  std::string id;  // "<ms>-<seq>"
  std::vector<std::pair<std::string, std::string>> fields;

  // The value of a field, nullopt when absent.
  std::optional<std::string> Field(std::string_view name) const;
};

struct PendingEntry {
  std::string id;
  std::string consumer;
  std::chrono::milliseconds idle{0};
  std::int64_t delivery_count = 0;
};

struct ClaimedEntries {
  std::vector<StreamEntry> entries;      // now pending to the claiming consumer
  std::vector<std::string> deleted_ids;  // were pending but the entry is gone (XDEL/trim)
  std::string next_cursor = "0-0";       // "0-0": the scan reached the end of the PEL
};

// XGROUP CREATE <stream> <group> 0 MKSTREAM; an existing group is fine (BUSYGROUP ignored).
Status EnsureConsumerGroup(RedisConnection& connection, const std::string& stream,
                           const std::string& group);

// XADD <stream> * field value...; returns the new entry's id.
StatusOr<std::string> StreamAdd(RedisConnection& connection, const std::string& stream,
                                const std::vector<std::pair<std::string, std::string>>& fields);

// XREADGROUP GROUP <group> <consumer> COUNT <count> [BLOCK <block>] STREAMS <stream> >
// New entries only; empty when none arrived within `block` (zero block: do not wait).
StatusOr<std::vector<StreamEntry>> StreamReadGroup(RedisConnection& connection,
                                                   const std::string& stream,
                                                   const std::string& group,
                                                   const std::string& consumer, int count,
                                                   std::chrono::milliseconds block);

// XAUTOCLAIM <stream> <group> <consumer> <min_idle> <cursor> COUNT <count> (Redis >= 6.2).
StatusOr<ClaimedEntries> StreamAutoClaim(RedisConnection& connection, const std::string& stream,
                                         const std::string& group, const std::string& consumer,
                                         std::chrono::milliseconds min_idle,
                                         const std::string& cursor, int count);

// XACK; returns how many of `ids` were pending (0 when already acknowledged).
StatusOr<std::int64_t> StreamAck(RedisConnection& connection, const std::string& stream,
                                 const std::string& group, const std::vector<std::string>& ids);

// XPENDING <stream> <group> - + <count>: the oldest pending entries with their delivery
// counts.
StatusOr<std::vector<PendingEntry>> StreamPending(RedisConnection& connection,
                                                  const std::string& stream,
                                                  const std::string& group, int count);

// The pending entry with this id, nullopt when it is not pending.
StatusOr<std::optional<PendingEntry>> StreamPendingEntry(RedisConnection& connection,
                                                         const std::string& stream,
                                                         const std::string& group,
                                                         const std::string& id);

// XLEN.
StatusOr<std::int64_t> StreamLength(RedisConnection& connection, const std::string& stream);

// XRANGE <stream> <start> <end> COUNT <count>.
StatusOr<std::vector<StreamEntry>> StreamRange(RedisConnection& connection,
                                               const std::string& stream, const std::string& start,
                                               const std::string& end, int count);

// Parses one entry reply [id, [field, value, ...]]. Exposed for the queue's script replies.
StatusOr<StreamEntry> ParseStreamEntry(const RedisReply& reply);

}  // namespace sgalign::redis

#include "service/redis/redis_streams.h"

#include <algorithm>

namespace sgalign::redis {
namespace {

Status Malformed(std::string_view command, const RedisReply& reply) {
  return Internal("redis {}: unexpected reply {}", command, reply.Describe());
}

StatusOr<std::vector<StreamEntry>> ParseEntryList(const RedisReply& list) {
  std::vector<StreamEntry> entries;
  if (list.is_nil()) return entries;
  if (!list.is_array()) return Malformed("stream entries", list);
  entries.reserve(list.elements.size());
  for (const RedisReply& element : list.elements) {
    // A claimed entry that was deleted can appear as nil in older servers; skip it.
    if (element.is_nil()) continue;
    SGALIGN_ASSIGN_OR_RETURN(StreamEntry entry, ParseStreamEntry(element));
    entries.push_back(std::move(entry));
  }
  return entries;
}

StatusOr<PendingEntry> ParsePendingEntry(const RedisReply& reply) {
  if (!reply.is_array() || reply.elements.size() != 4) return Malformed("XPENDING", reply);
  PendingEntry entry;
  auto id = reply.elements[0].AsString();
  auto consumer = reply.elements[1].AsString();
  auto idle = reply.elements[2].AsInteger();
  auto count = reply.elements[3].AsInteger();
  if (!id || !consumer || !idle || !count) return Malformed("XPENDING", reply);
  entry.id = *id;
  entry.consumer = *consumer;
  entry.idle = std::chrono::milliseconds(*idle);
  entry.delivery_count = *count;
  return entry;
}

}  // namespace

std::optional<std::string> StreamEntry::Field(std::string_view name) const {
  for (const auto& [key, value] : fields) {
    if (key == name) return value;
  }
  return std::nullopt;
}

StatusOr<StreamEntry> ParseStreamEntry(const RedisReply& reply) {
  if (!reply.is_array() || reply.elements.size() != 2) return Malformed("stream entry", reply);
  StreamEntry entry;
  std::optional<std::string> id = reply.elements[0].AsString();
  if (!id) return Malformed("stream entry", reply);
  entry.id = *id;
  const RedisReply& fields = reply.elements[1];
  if (fields.is_nil()) return entry;  // entry deleted while pending
  if (!fields.is_array() || fields.elements.size() % 2 != 0) {
    return Malformed("stream entry fields", fields);
  }
  for (std::size_t i = 0; i < fields.elements.size(); i += 2) {
    auto key = fields.elements[i].AsString();
    auto value = fields.elements[i + 1].AsString();
    if (!key || !value) return Malformed("stream entry field", fields);
    entry.fields.emplace_back(std::move(*key), std::move(*value));
  }
  return entry;
}

Status EnsureConsumerGroup(RedisConnection& connection, const std::string& stream,
                           const std::string& group) {
  SGALIGN_ASSIGN_OR_RETURN(
      RedisReply reply, connection.Command({"XGROUP", "CREATE", stream, group, "0", "MKSTREAM"}));
  if (reply.is_error() && reply.ErrorCode() != "BUSYGROUP") {
    return Internal("redis XGROUP CREATE {} {}: {}", stream, group, reply.str);
  }
  return Status::Ok();
}

StatusOr<std::string> StreamAdd(RedisConnection& connection, const std::string& stream,
                                const std::vector<std::pair<std::string, std::string>>& fields) {
  std::vector<std::string> command = {"XADD", stream, "*"};
  for (const auto& [key, value] : fields) {
    command.push_back(key);
    command.push_back(value);
  }
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call(command));
  std::optional<std::string> id = reply.AsString();
  if (!id) return Malformed("XADD", reply);
  return *id;
}

StatusOr<std::vector<StreamEntry>> StreamReadGroup(RedisConnection& connection,
                                                   const std::string& stream,
                                                   const std::string& group,
                                                   const std::string& consumer, int count,
                                                   std::chrono::milliseconds block) {
  std::vector<std::string> command = {"XREADGROUP", "GROUP", group,
                                      consumer,     "COUNT", std::to_string(std::max(1, count))};
  if (block.count() > 0) {
    command.push_back("BLOCK");
    command.push_back(std::to_string(block.count()));
  }
  command.insert(command.end(), {"STREAMS", stream, ">"});
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call(command));
  // Reply: nil (timeout) or [[stream, [entries...]]].
  if (reply.is_nil()) return std::vector<StreamEntry>{};
  if (!reply.is_array() || reply.elements.empty()) return Malformed("XREADGROUP", reply);
  const RedisReply& per_stream = reply.elements[0];
  if (!per_stream.is_array() || per_stream.elements.size() != 2) {
    return Malformed("XREADGROUP", per_stream);
  }
  return ParseEntryList(per_stream.elements[1]);
}

StatusOr<ClaimedEntries> StreamAutoClaim(RedisConnection& connection, const std::string& stream,
                                         const std::string& group, const std::string& consumer,
                                         std::chrono::milliseconds min_idle,
                                         const std::string& cursor, int count) {
  SGALIGN_ASSIGN_OR_RETURN(
      RedisReply reply,
      connection.Call({"XAUTOCLAIM", stream, group, consumer, std::to_string(min_idle.count()),
                       cursor, "COUNT", std::to_string(std::max(1, count))}));
  // Reply (Redis 7): [next-cursor, [entries...], [deleted ids...]]; 6.2 has no third element.
  if (!reply.is_array() || reply.elements.size() < 2) return Malformed("XAUTOCLAIM", reply);
  ClaimedEntries claimed;
  std::optional<std::string> next = reply.elements[0].AsString();
  if (!next) return Malformed("XAUTOCLAIM", reply);
  claimed.next_cursor = *next;
  SGALIGN_ASSIGN_OR_RETURN(claimed.entries, ParseEntryList(reply.elements[1]));
  if (reply.elements.size() >= 3 && reply.elements[2].is_array()) {
    for (const RedisReply& id : reply.elements[2].elements) {
      if (auto text = id.AsString()) claimed.deleted_ids.push_back(*text);
    }
  }
  return claimed;
}

StatusOr<std::int64_t> StreamAck(RedisConnection& connection, const std::string& stream,
                                 const std::string& group, const std::vector<std::string>& ids) {
  if (ids.empty()) return std::int64_t{0};
  std::vector<std::string> command = {"XACK", stream, group};
  command.insert(command.end(), ids.begin(), ids.end());
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call(command));
  std::optional<std::int64_t> acked = reply.AsInteger();
  if (!acked) return Malformed("XACK", reply);
  return *acked;
}

StatusOr<std::vector<PendingEntry>> StreamPending(RedisConnection& connection,
                                                  const std::string& stream,
                                                  const std::string& group, int count) {
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call({"XPENDING", stream, group, "-", "+",
                                                              std::to_string(std::max(1, count))}));
  if (!reply.is_array()) return Malformed("XPENDING", reply);
  std::vector<PendingEntry> pending;
  pending.reserve(reply.elements.size());
  for (const RedisReply& element : reply.elements) {
    SGALIGN_ASSIGN_OR_RETURN(PendingEntry entry, ParsePendingEntry(element));
    pending.push_back(std::move(entry));
  }
  return pending;
}

StatusOr<std::optional<PendingEntry>> StreamPendingEntry(RedisConnection& connection,
                                                         const std::string& stream,
                                                         const std::string& group,
                                                         const std::string& id) {
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                           connection.Call({"XPENDING", stream, group, id, id, "1"}));
  if (!reply.is_array()) return Malformed("XPENDING", reply);
  if (reply.elements.empty()) return std::optional<PendingEntry>{};
  SGALIGN_ASSIGN_OR_RETURN(PendingEntry entry, ParsePendingEntry(reply.elements[0]));
  return std::optional<PendingEntry>(std::move(entry));
}

StatusOr<std::int64_t> StreamLength(RedisConnection& connection, const std::string& stream) {
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call({"XLEN", stream}));
  std::optional<std::int64_t> length = reply.AsInteger();
  if (!length) return Malformed("XLEN", reply);
  return *length;
}

StatusOr<std::vector<StreamEntry>> StreamRange(RedisConnection& connection,
                                               const std::string& stream, const std::string& start,
                                               const std::string& end, int count) {
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call({"XRANGE", stream, start, end, "COUNT",
                                                              std::to_string(std::max(1, count))}));
  return ParseEntryList(reply);
}

}  // namespace sgalign::redis

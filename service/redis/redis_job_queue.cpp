#include "service/redis/redis_job_queue.h"

#include <algorithm>
#include <atomic>
#include <random>
#include <string>
#include <vector>

#include "service/redis/redis_errors.h"
#include "service/redis/redis_keys.h"
#include "service/redis/redis_queue_lua.h"
#include "service/redis/redis_script.h"
#include "service/redis/redis_server_info.h"
#include "service/redis/redis_streams.h"

namespace sgalign::redis {
namespace {

using service::EnqueueOptions;
using service::QueueMessage;
using service::QueueStats;
using service::WallClock;
using service::WallTime;
using std::chrono::milliseconds;

// 128 random bits as hex: message ids are made by the client so that a resent Enqueue is
// recognised (redis_queue_lua.h, kEnqueue).
std::string NewMessageId() {
  thread_local std::mt19937_64 rng{std::random_device{}()};
  return fmt::format("{:016x}{:016x}", rng(), rng());
}

WallTime FromMillis(std::int64_t ms) { return WallTime(milliseconds(ms)); }

std::int64_t ParseInt(const std::string& text, std::int64_t fallback) {
  return ParseInt64(text).value_or(fallback);
}

// delivery_id = "<stream entry id>/<message id>/<delivery number>".
struct DeliveryRef {
  std::string entry;
  std::string mid;
  std::string deliveries;
};

std::string FormatDeliveryId(const DeliveryRef& ref) {
  return fmt::format("{}/{}/{}", ref.entry, ref.mid, ref.deliveries);
}

StatusOr<DeliveryRef> ParseDeliveryId(const std::string& id) {
  const auto first = id.find('/');
  const auto second = first == std::string::npos ? first : id.find('/', first + 1);
  if (first == std::string::npos || second == std::string::npos || first == 0 ||
      second == first + 1 || second + 1 >= id.size()) {
    return InvalidArgument("malformed delivery id '{}' (not from the Redis queue)", id);
  }
  return DeliveryRef{id.substr(0, first), id.substr(first + 1, second - first - 1),
                     id.substr(second + 1)};
}

std::string Prelude(const char* body) { return std::string(lua::kQueuePrelude) + body; }

class RedisJobQueue final : public service::JobQueue {
 public:
  RedisJobQueue(std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& options)
      : pool_(std::move(pool)),
        options_(options),
        keys_(pool_->config().key_prefix),
        enqueue_("queue_enqueue", Prelude(lua::kEnqueue)),
        dequeue_("queue_dequeue", Prelude(lua::kDequeue)),
        ack_("queue_ack", Prelude(lua::kAck)),
        release_("queue_release", Prelude(lua::kRelease)),
        dead_letter_("queue_dead_letter", Prelude(lua::kDeadLetter)),
        touch_("queue_touch", Prelude(lua::kTouch)),
        stats_("queue_stats", lua::kStats) {}

  Status Enqueue(const std::string& job_id, std::string payload,
                 const EnqueueOptions& options) override {
    if (shut_down_.load()) return {StatusCode::kUnavailable, "the job queue is shut down"};
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(enqueue_, {keys_.Queue(), keys_.QueueDelayed()},
            {keys_.prefix(), NewMessageId(), job_id, std::move(payload),
             std::to_string(std::max<std::int64_t>(0, options.delay.count())),
             options.exempt_from_limit ? "1" : "0", std::to_string(options_.max_depth)}));
    if (reply.is_error()) {
      if (reply.ErrorCode() == "QUEUE_FULL") {
        return ResourceExhausted(
            "the job queue is full ({} jobs waiting or running, limit {}); retry later",
            reply.str.substr(reply.str.find(' ') + 1), options_.max_depth);
      }
      return StatusFromErrorReply(reply, "enqueue");
    }
    return Status::Ok();
  }

  StatusOr<std::optional<QueueMessage>> Dequeue(const std::string& consumer,
                                                milliseconds wait) override {
    const auto give_up = std::chrono::steady_clock::now() + wait;
    while (!shut_down_.load()) {
      SGALIGN_ASSIGN_OR_RETURN(std::optional<QueueMessage> message, TryDeliver(consumer, ""));
      if (message) return message;
      const auto left = std::chrono::duration_cast<milliseconds>(
          give_up - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      // Wait for a new entry; a reclaim or a due delayed message is found by the next try.
      const milliseconds slice = std::clamp(left, milliseconds(1), options_.block_slice);
      std::vector<StreamEntry> entries;
      {
        auto lease = pool_->Acquire();
        auto read = StreamReadGroup(*lease, keys_.Queue(), kConsumerGroup, consumer, 1, slice);
        if (!read.ok() && read.status().message().find("NOGROUP") != std::string::npos) {
          SGALIGN_RETURN_IF_ERROR(EnsureConsumerGroup(*lease, keys_.Queue(), kConsumerGroup));
          continue;
        }
        SGALIGN_ASSIGN_OR_RETURN(entries, std::move(read));
      }
      if (!entries.empty()) {
        SGALIGN_ASSIGN_OR_RETURN(message, TryDeliver(consumer, entries.front().id));
        if (message) return message;
      }
    }
    return std::optional<QueueMessage>{};
  }

  Status Ack(const QueueMessage& message) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             Run(ack_, {keys_.Queue(), keys_.QueueDelayed()},
                                 {keys_.prefix(), kConsumerGroup, ref.entry, ref.mid}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "ack");
    return Status::Ok();
  }

  Status Release(const QueueMessage& message, milliseconds delay) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(release_, {keys_.Queue(), keys_.QueueDelayed()},
            {keys_.prefix(), kConsumerGroup, ref.entry, ref.mid, ref.deliveries,
             std::to_string(std::max<std::int64_t>(0, delay.count()))}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "release");
    return Status::Ok();
  }

  Status DeadLetter(const QueueMessage& message, const Status& reason) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(dead_letter_, {keys_.Queue(), keys_.DeadLetters()},
            {keys_.prefix(), kConsumerGroup, ref.entry, ref.mid, ref.deliveries,
             message.delivery_id, std::to_string(static_cast<int>(reason.code())),
             reason.message(), std::to_string(std::max<std::int64_t>(1, options_.max_dead_letters))}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "dead-letter");
    return Status::Ok();
  }

  Status Touch(const QueueMessage& message) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             Run(touch_, {keys_.Queue()},
                                 {keys_.prefix(), kConsumerGroup, ref.entry, ref.mid,
                                  ref.deliveries}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "touch");
    return Status::Ok();
  }

  StatusOr<QueueStats> Stats() override {
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(stats_, {keys_.Queue(), keys_.QueueDelayed(), keys_.DeadLetters()}, {kConsumerGroup}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "queue stats");
    if (!reply.is_array() || reply.elements.size() != 4) {
      return Internal("queue stats: unexpected reply {}", reply.Describe());
    }
    QueueStats stats;
    stats.ready = reply.elements[0].AsInteger().value_or(0);
    stats.delayed = reply.elements[1].AsInteger().value_or(0);
    stats.in_flight = reply.elements[2].AsInteger().value_or(0);
    stats.dead_lettered = reply.elements[3].AsInteger().value_or(0);
    return stats;
  }

  StatusOr<std::vector<service::DeadLetter>> ListDeadLetters(int limit) override {
    std::vector<service::DeadLetter> letters;
    if (limit <= 0) return letters;
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             lease->Call({"XREVRANGE", keys_.DeadLetters(), "+", "-", "COUNT",
                                          std::to_string(limit)}));
    if (!reply.is_array()) return Internal("dead letters: unexpected reply {}", reply.Describe());
    for (const RedisReply& element : reply.elements) {
      SGALIGN_ASSIGN_OR_RETURN(StreamEntry entry, ParseStreamEntry(element));
      service::DeadLetter letter;
      letter.message.delivery_id = entry.Field("delivery_id").value_or("");
      letter.message.job_id = entry.Field("job_id").value_or("");
      letter.message.payload = entry.Field("payload").value_or("");
      letter.message.delivery_count =
          static_cast<std::int32_t>(ParseInt(entry.Field("delivery_count").value_or("0"), 0));
      letter.message.enqueue_time = FromMillis(ParseInt(entry.Field("enqueue_ms").value_or("0"), 0));
      const auto code = ParseInt(entry.Field("reason_code").value_or("2"), 2);
      letter.reason = Status(code >= 1 && code <= 16 ? static_cast<StatusCode>(code)
                                                     : StatusCode::kUnknown,
                             entry.Field("reason_message").value_or(""));
      letter.time = FromMillis(ParseInt(entry.Field("time_ms").value_or("0"), 0));
      letters.push_back(std::move(letter));
    }
    return letters;
  }

  void Shutdown() override { shut_down_.store(true); }

 private:
  // Runs a script; a consumer group lost with its stream (Redis restarted without persistence)
  // is created again and the script repeated once.
  StatusOr<RedisReply> Run(const RedisScript& script, const std::vector<std::string>& keys,
                           const std::vector<std::string>& args) {
    auto lease = pool_->Acquire();
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, script.Run(*lease, keys, args));
    if (reply.is_error() && reply.ErrorCode() == "NOGROUP") {
      SGALIGN_RETURN_IF_ERROR(EnsureConsumerGroup(*lease, keys_.Queue(), kConsumerGroup));
      SGALIGN_ASSIGN_OR_RETURN(reply, script.Run(*lease, keys, args));
    }
    return reply;
  }

  StatusOr<std::optional<QueueMessage>> TryDeliver(const std::string& consumer,
                                                   const std::string& read_entry) {
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(dequeue_, {keys_.Queue(), keys_.QueueDelayed(), keys_.QueueClaimCursor()},
            {keys_.prefix(), kConsumerGroup, consumer,
             std::to_string(options_.visibility_timeout.count()), read_entry}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "dequeue");
    if (reply.is_nil()) return std::optional<QueueMessage>{};
    if (!reply.is_array() || reply.elements.size() != 6) {
      return Internal("dequeue: unexpected reply {}", reply.Describe());
    }
    const auto field = [&](std::size_t i) { return reply.elements[i].AsString().value_or(""); };
    DeliveryRef ref{field(0), field(1), field(2)};
    QueueMessage message;
    message.delivery_id = FormatDeliveryId(ref);
    message.delivery_count = static_cast<std::int32_t>(ParseInt(ref.deliveries, 1));
    message.job_id = field(3);
    message.payload = field(4);
    message.enqueue_time = FromMillis(ParseInt(field(5), 0));
    return std::optional<QueueMessage>(std::move(message));
  }

  std::shared_ptr<RedisConnectionPool> pool_;
  const RedisQueueOptions options_;
  const RedisKeys keys_;
  const RedisScript enqueue_;
  const RedisScript dequeue_;
  const RedisScript ack_;
  const RedisScript release_;
  const RedisScript dead_letter_;
  const RedisScript touch_;
  const RedisScript stats_;
  std::atomic<bool> shut_down_{false};
};

}  // namespace

StatusOr<std::unique_ptr<service::JobQueue>> CreateRedisJobQueue(
    std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& options) {
  if (pool == nullptr) return InvalidArgument("CreateRedisJobQueue: no connection pool");
  if (options.max_depth <= 0) {
    return InvalidArgument("redis queue: max_depth must be positive, got {}", options.max_depth);
  }
  if (options.block_slice >= pool->config().command_timeout) {
    return InvalidArgument("redis queue: block_slice ({} ms) must be below the command timeout "
                           "({} ms)",
                           options.block_slice.count(), pool->config().command_timeout.count());
  }
  {
    auto lease = pool->Acquire();
    SGALIGN_RETURN_IF_ERROR(CheckRedisVersion(*lease));
    SGALIGN_RETURN_IF_ERROR(
        EnsureConsumerGroup(*lease, RedisKeys(pool->config().key_prefix).Queue(), kConsumerGroup));
  }
  return std::unique_ptr<service::JobQueue>(new RedisJobQueue(std::move(pool), options));
}

}  // namespace sgalign::redis

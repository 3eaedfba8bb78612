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

static_assert(static_cast<int>(service::JobKind::kMosaic) == 4,
              "redis_queue_lua.h (kind_lane) names the mosaic kind by its number");

// The lane's name in the scripts (redis_queue_lua.h).
const char* LaneName(service::QueueLane lane) {
  return lane == service::QueueLane::kPriority ? "p" : "b";
}

// delivery_id = "<stream entry id>/<message id>/<delivery number>/<lane of the entry's stream>";
// without the last part (a delivery made before lanes) the entry is in the bulk stream.
struct DeliveryRef {
  std::string entry;
  std::string mid;
  std::string deliveries;
  std::string entry_lane = "b";
};

std::string FormatDeliveryId(const DeliveryRef& ref) {
  return fmt::format("{}/{}/{}/{}", ref.entry, ref.mid, ref.deliveries, ref.entry_lane);
}

StatusOr<DeliveryRef> ParseDeliveryId(const std::string& id) {
  const auto first = id.find('/');
  const auto second = first == std::string::npos ? first : id.find('/', first + 1);
  if (first == std::string::npos || second == std::string::npos || first == 0 ||
      second == first + 1 || second + 1 >= id.size()) {
    return InvalidArgument("malformed delivery id '{}' (not from the Redis queue)", id);
  }
  DeliveryRef ref{id.substr(0, first), id.substr(first + 1, second - first - 1),
                  id.substr(second + 1)};
  if (const auto third = ref.deliveries.find('/'); third != std::string::npos) {
    ref.entry_lane = ref.deliveries.substr(third + 1);
    ref.deliveries.resize(third);
    if (ref.entry_lane != "p" && ref.entry_lane != "b") {
      return InvalidArgument("malformed delivery id '{}' (unknown lane)", id);
    }
  }
  return ref;
}

std::string Prelude(const char* body) { return std::string(lua::kQueuePrelude) + body; }

Status EnsureConsumerGroups(RedisConnection& connection, const RedisKeys& keys) {
  SGALIGN_RETURN_IF_ERROR(EnsureConsumerGroup(connection, keys.PriorityQueue(), kConsumerGroup));
  return EnsureConsumerGroup(connection, keys.Queue(), kConsumerGroup);
}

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
    const std::int64_t limit = LaneDepthLimit(options_, options.lane);
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             Run(enqueue_, {},
                                 {keys_.prefix(), NewMessageId(), job_id, std::move(payload),
                                  std::to_string(std::max<std::int64_t>(0, options.delay.count())),
                                  options.exempt_from_limit ? "1" : "0", std::to_string(limit),
                                  LaneName(options.lane)}));
    if (reply.is_error()) {
      if (reply.ErrorCode() == "QUEUE_FULL") {
        return QueueFullStatus(reply.str, options.lane, limit);
      }
      return StatusFromErrorReply(reply, "enqueue");
    }
    return Status::Ok();
  }

  StatusOr<std::optional<QueueMessage>> Dequeue(const std::string& consumer,
                                                milliseconds wait) override {
    const auto give_up = std::chrono::steady_clock::now() + wait;
    while (!shut_down_.load()) {
      SGALIGN_ASSIGN_OR_RETURN(Delivery delivery, TryDeliver(consumer));
      if (delivery.message) return std::move(delivery.message);
      const auto left =
          std::chrono::duration_cast<milliseconds>(give_up - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      // Wait for a new entry in either lane (XREAD reads without taking: the next try takes
      // it, from the lane the policy picks); a reclaim or a due delayed message is found by the
      // next try.
      const milliseconds slice = std::clamp(left, milliseconds(1), options_.block_slice);
      auto lease = pool_->Acquire();
      SGALIGN_RETURN_IF_ERROR(
          lease
              ->Call({"XREAD", "COUNT", "1", "BLOCK", std::to_string(slice.count()), "STREAMS",
                      keys_.PriorityQueue(), keys_.Queue(), delivery.last_priority_entry,
                      delivery.last_bulk_entry})
              .status());
    }
    return std::optional<QueueMessage>{};
  }

  Status Ack(const QueueMessage& message) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(ack_, {}, {keys_.prefix(), kConsumerGroup, ref.entry, ref.mid, ref.entry_lane}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "ack");
    return Status::Ok();
  }

  Status Release(const QueueMessage& message, milliseconds delay) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(release_, {},
            {keys_.prefix(), kConsumerGroup, ref.entry, ref.mid, ref.deliveries,
             std::to_string(std::max<std::int64_t>(0, delay.count())), ref.entry_lane}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "release");
    return Status::Ok();
  }

  Status DeadLetter(const QueueMessage& message, const Status& reason) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply,
        Run(dead_letter_, {keys_.DeadLetters()},
            {keys_.prefix(), kConsumerGroup, ref.entry, ref.mid, ref.deliveries,
             message.delivery_id, std::to_string(static_cast<int>(reason.code())), reason.message(),
             std::to_string(std::max<std::int64_t>(1, options_.max_dead_letters)),
             ref.entry_lane}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "dead-letter");
    return Status::Ok();
  }

  Status Touch(const QueueMessage& message) override {
    SGALIGN_ASSIGN_OR_RETURN(DeliveryRef ref, ParseDeliveryId(message.delivery_id));
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Run(touch_, {},
                                                   {keys_.prefix(), kConsumerGroup, ref.entry,
                                                    ref.mid, ref.deliveries, ref.entry_lane}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "touch");
    return Status::Ok();
  }

  StatusOr<QueueStats> Stats() override {
    SGALIGN_ASSIGN_OR_RETURN(
        RedisReply reply, Run(stats_,
                              {keys_.PriorityQueue(), keys_.PriorityQueueDelayed(), keys_.Queue(),
                               keys_.QueueDelayed(), keys_.DeadLetters()},
                              {kConsumerGroup}));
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
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, lease->Call({"XREVRANGE", keys_.DeadLetters(), "+",
                                                            "-", "COUNT", std::to_string(limit)}));
    if (!reply.is_array()) return Internal("dead letters: unexpected reply {}", reply.Describe());
    for (const RedisReply& element : reply.elements) {
      SGALIGN_ASSIGN_OR_RETURN(StreamEntry entry, ParseStreamEntry(element));
      service::DeadLetter letter;
      letter.message.delivery_id = entry.Field("delivery_id").value_or("");
      letter.message.job_id = entry.Field("job_id").value_or("");
      letter.message.payload = entry.Field("payload").value_or("");
      letter.message.delivery_count =
          static_cast<std::int32_t>(ParseInt(entry.Field("delivery_count").value_or("0"), 0));
      letter.message.enqueue_time =
          FromMillis(ParseInt(entry.Field("enqueue_ms").value_or("0"), 0));
      const auto code = ParseInt(entry.Field("reason_code").value_or("2"), 2);
      letter.reason =
          Status(code >= 1 && code <= 16 ? static_cast<StatusCode>(code) : StatusCode::kUnknown,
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
      SGALIGN_RETURN_IF_ERROR(EnsureConsumerGroups(*lease, keys_));
      SGALIGN_ASSIGN_OR_RETURN(reply, script.Run(*lease, keys, args));
    }
    return reply;
  }

  // A message, or where a blocking read for the next one starts in each lane.
  struct Delivery {
    std::optional<QueueMessage> message;
    std::string last_priority_entry;
    std::string last_bulk_entry;
  };

  StatusOr<Delivery> TryDeliver(const std::string& consumer) {
    SGALIGN_ASSIGN_OR_RETURN(RedisReply reply,
                             Run(dequeue_, {},
                                 {keys_.prefix(), kConsumerGroup, consumer,
                                  std::to_string(options_.visibility_timeout.count()),
                                  std::to_string(service::kPriorityBurst)}));
    if (reply.is_error()) return StatusFromErrorReply(reply, "dequeue");
    const auto field = [&](std::size_t i) { return reply.elements[i].AsString().value_or(""); };
    if (reply.is_array() && reply.elements.size() == 2) {
      return Delivery{std::nullopt, field(0), field(1)};
    }
    if (!reply.is_array() || reply.elements.size() != 7) {
      return Internal("dequeue: unexpected reply {}", reply.Describe());
    }
    DeliveryRef ref{field(0), field(1), field(2), field(6)};
    QueueMessage message;
    message.delivery_id = FormatDeliveryId(ref);
    message.delivery_count = static_cast<std::int32_t>(ParseInt(ref.deliveries, 1));
    message.job_id = field(3);
    message.payload = field(4);
    message.enqueue_time = FromMillis(ParseInt(field(5), 0));
    return Delivery{std::move(message), {}, {}};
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

Status QueueFullStatus(const std::string& error, service::QueueLane lane, std::int64_t limit) {
  const auto space = error.find(' ');
  return ResourceExhausted(
      "the job queue is full ({} {} tasks waiting or running, limit {}); retry later",
      space == std::string::npos ? std::string("?") : error.substr(space + 1),
      lane == service::QueueLane::kPriority ? "small-job" : "bulk", limit);
}

StatusOr<std::unique_ptr<service::JobQueue>> CreateRedisJobQueue(
    std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& options) {
  if (pool == nullptr) return InvalidArgument("CreateRedisJobQueue: no connection pool");
  if (options.max_depth <= 0) {
    return InvalidArgument("redis queue: max_depth must be positive, got {}", options.max_depth);
  }
  if (options.max_priority_depth && *options.max_priority_depth <= 0) {
    return InvalidArgument("redis queue: max_priority_depth must be positive, got {}",
                           *options.max_priority_depth);
  }
  if (options.block_slice >= pool->config().command_timeout) {
    return InvalidArgument(
        "redis queue: block_slice ({} ms) must be below the command timeout "
        "({} ms)",
        options.block_slice.count(), pool->config().command_timeout.count());
  }
  {
    auto lease = pool->Acquire();
    SGALIGN_RETURN_IF_ERROR(CheckRedisVersion(*lease));
    SGALIGN_RETURN_IF_ERROR(EnsureConsumerGroups(*lease, RedisKeys(pool->config().key_prefix)));
  }
  return std::unique_ptr<service::JobQueue>(new RedisJobQueue(std::move(pool), options));
}

}  // namespace sgalign::redis

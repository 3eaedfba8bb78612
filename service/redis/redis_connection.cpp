#include "service/redis/redis_connection.h"

#include <sys/time.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include <hiredis/hiredis.h>

namespace sgalign::redis {
namespace {

using Clock = std::chrono::steady_clock;

Status Unavailable(std::string message) { return {StatusCode::kUnavailable, std::move(message)}; }

timeval ToTimeval(std::chrono::milliseconds ms) {
  timeval tv{};
  tv.tv_sec = static_cast<decltype(tv.tv_sec)>(ms.count() / 1000);
  tv.tv_usec = static_cast<decltype(tv.tv_usec)>((ms.count() % 1000) * 1000);
  return tv;
}

RedisReply CopyReply(const redisReply& reply) {
  RedisReply out;
  switch (reply.type) {
    case REDIS_REPLY_STRING:
      out.type = RedisReply::Type::kString;
      out.str.assign(reply.str, reply.len);
      break;
    case REDIS_REPLY_STATUS:
      out.type = RedisReply::Type::kStatus;
      out.str.assign(reply.str, reply.len);
      break;
    case REDIS_REPLY_ERROR:
      out.type = RedisReply::Type::kError;
      out.str.assign(reply.str, reply.len);
      break;
    case REDIS_REPLY_INTEGER:
      out.type = RedisReply::Type::kInteger;
      out.integer = reply.integer;
      break;
    case REDIS_REPLY_ARRAY:
      out.type = RedisReply::Type::kArray;
      out.elements.reserve(reply.elements);
      for (std::size_t i = 0; i < reply.elements; ++i) {
        out.elements.push_back(CopyReply(*reply.element[i]));
      }
      break;
    default:
      out.type = RedisReply::Type::kNil;
      break;
  }
  return out;
}

// Error replies that mean "not now" rather than "no": Redis is loading its data set after a
// restart, or a replica has lost its primary.
bool IsTransientError(const RedisReply& reply) {
  const std::string_view code = reply.ErrorCode();
  return code == "LOADING" || code == "MASTERDOWN" || code == "TRYAGAIN";
}

struct ReplyDeleter {
  void operator()(redisReply* reply) const { freeReplyObject(reply); }
};
using ReplyPtr = std::unique_ptr<redisReply, ReplyDeleter>;

// Sends argv on a live context; nullptr means a transport failure (context->err is set).
ReplyPtr SendArgv(redisContext* context, const std::vector<std::string>& args) {
  std::vector<const char*> argv;
  std::vector<std::size_t> lengths;
  argv.reserve(args.size());
  lengths.reserve(args.size());
  for (const std::string& arg : args) {
    argv.push_back(arg.data());
    lengths.push_back(arg.size());
  }
  void* raw = redisCommandArgv(context, static_cast<int>(argv.size()), argv.data(), lengths.data());
  return ReplyPtr(static_cast<redisReply*>(raw));
}

}  // namespace

void RedisConnection::ContextDeleter::operator()(redisContext* context) const {
  redisFree(context);
}

RedisConnection::RedisConnection(RedisConfig config) : config_(std::move(config)) {}
RedisConnection::~RedisConnection() = default;

RedisConnection::RedisConnection(RedisConnection&& other) noexcept
    : config_(std::move(other.config_)),
      context_(std::move(other.context_)),
      connect_count_(other.connect_count_),
      interrupted_(other.interrupted_.load()) {}

RedisConnection& RedisConnection::operator=(RedisConnection&& other) noexcept {
  config_ = std::move(other.config_);
  context_ = std::move(other.context_);
  connect_count_ = other.connect_count_;
  interrupted_.store(other.interrupted_.load());
  return *this;
}

Status RedisConnection::ConnectOnce() {
  const RedisEndpoint& endpoint = config_.endpoint;
  ContextPtr context(redisConnectWithTimeout(endpoint.host.c_str(), endpoint.port,
                                             ToTimeval(config_.connect_timeout)));
  if (context == nullptr) return Unavailable("redis: cannot allocate a connection context");
  if (context->err != 0) {
    return Unavailable(
        fmt::format("redis {}: connect failed: {}", endpoint.ToString(), context->errstr));
  }
  if (redisSetTimeout(context.get(), ToTimeval(config_.command_timeout)) != REDIS_OK) {
    return Unavailable(fmt::format("redis {}: cannot set the command timeout: {}",
                                   endpoint.ToString(), context->errstr));
  }
  redisEnableKeepAlive(context.get());

  auto handshake = [&](const std::vector<std::string>& args) -> Status {
    ReplyPtr reply = SendArgv(context.get(), args);
    if (reply == nullptr) {
      return Unavailable(
          fmt::format("redis {}: {} failed: {}", endpoint.ToString(), args[0], context->errstr));
    }
    if (reply->type == REDIS_REPLY_ERROR) {
      // A wrong password or database is a configuration error, not an outage.
      return FailedPrecondition("redis {}: {} rejected: {}", endpoint.ToString(), args[0],
                                std::string(reply->str, reply->len));
    }
    return Status::Ok();
  };
  if (!endpoint.password.empty()) SGALIGN_RETURN_IF_ERROR(handshake({"AUTH", endpoint.password}));
  if (endpoint.db != 0) SGALIGN_RETURN_IF_ERROR(handshake({"SELECT", std::to_string(endpoint.db)}));

  context_ = std::move(context);
  ++connect_count_;
  return Status::Ok();
}

Status RedisConnection::EnsureConnected() {
  if (context_ != nullptr) return Status::Ok();
  const ReconnectPolicy& policy = config_.reconnect;
  const auto deadline = Clock::now() + policy.deadline;
  auto backoff = policy.initial_backoff;
  while (true) {
    Status status = ConnectOnce();
    if (status.ok() || status.code() != StatusCode::kUnavailable) return status;
    if (interrupted_.load()) return status.WithContext("interrupted");
    if (Clock::now() + backoff > deadline) {
      return status.WithContext(
          fmt::format("gave up reconnecting after {} ms", policy.deadline.count()));
    }
    std::this_thread::sleep_for(backoff);
    backoff = std::min(backoff * 2, policy.max_backoff);
  }
}

StatusOr<RedisReply> RedisConnection::Command(const std::vector<std::string>& args) {
  if (args.empty()) return InvalidArgument("redis: empty command");
  const auto deadline = Clock::now() + config_.reconnect.deadline;
  auto backoff = config_.reconnect.initial_backoff;
  while (true) {
    SGALIGN_RETURN_IF_ERROR(EnsureConnected());
    ReplyPtr reply = SendArgv(context_.get(), args);
    if (reply != nullptr) {
      RedisReply copy = CopyReply(*reply);
      // A restarted Redis answers LOADING until it has replayed its AOF: wait as for an outage.
      if (!IsTransientError(copy)) return copy;
      if (interrupted_.load() || Clock::now() + backoff > deadline) {
        return Unavailable(
            fmt::format("redis {}: {}: {}", config_.endpoint.ToString(), args[0], copy.str));
      }
      std::this_thread::sleep_for(backoff);
      backoff = std::min(backoff * 2, config_.reconnect.max_backoff);
      continue;
    }

    // Transport failure: the context is unusable. Drop it and send again on a new one.
    Status failure = Unavailable(fmt::format("redis {}: {} failed: {}", config_.endpoint.ToString(),
                                             args[0], context_->errstr));
    context_.reset();
    if (interrupted_.load()) return failure.WithContext("interrupted");
    if (Clock::now() + backoff > deadline) return failure;
    std::this_thread::sleep_for(backoff);
    backoff = std::min(backoff * 2, config_.reconnect.max_backoff);
  }
}

StatusOr<RedisReply> RedisConnection::Call(const std::vector<std::string>& args) {
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, Command(args));
  if (reply.is_error()) {
    if (reply.ErrorCode() == "OOM") {  // maxmemory reached: the client may retry later
      return ResourceExhausted("redis {}: out of memory ({})", args[0], reply.str);
    }
    return Internal("redis {}: {}", args[0], reply.str);
  }
  return reply;
}

}  // namespace sgalign::redis

// One connection to Redis (a hiredis context) that reconnects by itself.
//
// Contract:
// - Not thread-safe: a hiredis context must be used by one thread at a time. Share
//   connections between threads through RedisConnectionPool (one lease per call).
// - Owns its hiredis context (RAII); moving is allowed, copying is not.
// - Transport failures (connection refused, reset, EOF after a Redis restart, timeouts) drop
//   the context; the command is then sent again on a new connection, with exponential backoff
//   (ReconnectPolicy), until it gets an answer or the policy's deadline passes, when the call
//   fails with UNAVAILABLE. Every command the Redis backend sends is written to be safe to
//   repeat (idempotent scripts, SET NX, XACK), which is what makes the retry correct.
// - Error replies that mean "not yet" (LOADING while a restarted Redis replays its AOF,
//   MASTERDOWN, TRYAGAIN) are waited out the same way.
// - Any other error reply from Redis is not a transport failure: Command() returns it as a
//   reply of type kError, Call() turns it into a Status.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "service/redis/redis_config.h"
#include "service/redis/redis_reply.h"
#include "sgalign/core/status.h"

struct redisContext;

namespace sgalign::redis {

class RedisConnection {
 public:
  explicit RedisConnection(RedisConfig config);
  ~RedisConnection();
  RedisConnection(RedisConnection&&) noexcept;
  RedisConnection& operator=(RedisConnection&&) noexcept;
  RedisConnection(const RedisConnection&) = delete;
  RedisConnection& operator=(const RedisConnection&) = delete;

  // Sends one command (binary-safe arguments). Redis error replies come back as kError.
  // Fails with UNAVAILABLE when no answer could be had within the reconnect deadline.
  StatusOr<RedisReply> Command(const std::vector<std::string>& args);

  // As Command(), and an error reply becomes a Status: INTERNAL "redis <CMD>: <message>".
  StatusOr<RedisReply> Call(const std::vector<std::string>& args);

  // Opens the connection now if it is not open (with the reconnect policy).
  Status EnsureConnected();

  bool connected() const { return context_ != nullptr; }
  // Successful (re)connections so far; the first connect counts as one.
  int connect_count() const { return connect_count_; }
  const RedisConfig& config() const { return config_; }

  // Makes a connection attempt loop give up early (e.g. on shutdown); the interrupted call
  // fails with UNAVAILABLE. May be called from any thread.
  void Interrupt() { interrupted_.store(true); }

 private:
  struct ContextDeleter {
    void operator()(redisContext* context) const;
  };
  using ContextPtr = std::unique_ptr<redisContext, ContextDeleter>;

  // One connect attempt: TCP connect, timeouts, AUTH, SELECT.
  Status ConnectOnce();

  RedisConfig config_;
  ContextPtr context_;
  int connect_count_ = 0;
  std::atomic<bool> interrupted_{false};
};

}  // namespace sgalign::redis

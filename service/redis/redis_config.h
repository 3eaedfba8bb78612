// Where the Redis backend connects and how it behaves on connection loss.
//
// A RedisConfig is a plain value. ParseRedisUrl() reads the form the worker and the front end
// take on their command lines and in SGALIGN_REDIS: redis://[:password@]host[:port][/db].
// hiredis 0.14 has no TLS, so rediss:// is rejected with a clear error.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "sgalign/core/status.h"

namespace sgalign::redis {

struct RedisEndpoint {
  std::string host = "127.0.0.1";
  int port = 6379;
  int db = 0;
  std::string password;  // empty: no AUTH

  // "host:port/db", never the password (safe to log).
  std::string ToString() const;
};

// Reconnect with exponential backoff: initial, doubled up to max, for at most `deadline` per
// call before the call fails with UNAVAILABLE.
struct ReconnectPolicy {
  std::chrono::milliseconds initial_backoff{50};
  std::chrono::milliseconds max_backoff{2000};
  std::chrono::milliseconds deadline{30000};
};

struct RedisConfig {
  RedisEndpoint endpoint;
  // Every key the backend writes starts with this prefix, so several deployments (or tests)
  // can share one Redis database.
  std::string key_prefix = "sgalign:";
  std::chrono::milliseconds connect_timeout{2000};
  // Socket read/write timeout for one command. Must exceed the longest blocking read the
  // queue issues (RedisQueueOptions::block_timeout).
  std::chrono::milliseconds command_timeout{10000};
  ReconnectPolicy reconnect;
  // Connections the pool opens at most; callers wait for a free one beyond that.
  int max_connections = 16;
};

// Parses redis://[:password@]host[:port][/db]. Errors: INVALID_ARGUMENT naming the bad part.
StatusOr<RedisEndpoint> ParseRedisUrl(std::string_view url);

}  // namespace sgalign::redis

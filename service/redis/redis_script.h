// A Lua script run on Redis with EVALSHA, loaded (SCRIPT LOAD) on first use and again whenever
// Redis answers NOSCRIPT (its script cache is empty after a restart).
//
// Scripts are how the backend makes a check and a write one atomic step (queue-length limit +
// XADD, result SET NX + XACK...). A script signals a domain error with an error reply whose
// first word is an upper-case code (e.g. "QUEUE_FULL 1000"); Run() returns such replies as a
// reply of type kError so the caller can map the code to a Status.
//
// Thread-safety: a RedisScript may be shared by all threads; Run() takes the caller's
// connection.
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include "service/redis/redis_connection.h"

namespace sgalign::redis {

class RedisScript {
 public:
  RedisScript(std::string name, std::string source)
      : name_(std::move(name)), source_(std::move(source)) {}

  // Runs the script with KEYS and ARGV. Transport failures: UNAVAILABLE. Lua runtime errors
  // (a bug in the script): INTERNAL. Error replies raised by the script: a kError reply.
  StatusOr<RedisReply> Run(RedisConnection& connection, const std::vector<std::string>& keys,
                           const std::vector<std::string>& args) const;

  const std::string& name() const { return name_; }

 private:
  StatusOr<std::string> Load(RedisConnection& connection) const;

  std::string name_;
  std::string source_;
  mutable std::mutex mutex_;
  mutable std::string sha1_;  // guarded by mutex_; empty until loaded once
};

}  // namespace sgalign::redis

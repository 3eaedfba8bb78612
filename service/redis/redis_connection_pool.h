// A pool of RedisConnections shared by the threads of one process.
//
// Contract:
// - Thread-safe. Each Acquire() hands one connection to one caller exclusively until the
//   Lease is destroyed; hiredis contexts are never shared between threads.
// - Connections are opened lazily, up to RedisConfig::max_connections; beyond that Acquire()
//   waits for a lease to come back. A blocking stream read holds its lease for the whole block
//   time, so size the pool above the number of concurrent blocking readers.
// - The pool must outlive every Lease it handed out.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <vector>

#include "service/redis/redis_config.h"
#include "service/redis/redis_connection.h"

namespace sgalign::redis {

class RedisConnectionPool {
 public:
  class Lease {
   public:
    Lease(RedisConnectionPool* pool, std::unique_ptr<RedisConnection> connection)
        : pool_(pool), connection_(std::move(connection)) {}
    ~Lease();
    Lease(Lease&&) noexcept = default;
    Lease& operator=(Lease&&) = delete;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;

    RedisConnection* operator->() { return connection_.get(); }
    RedisConnection& operator*() { return *connection_; }

   private:
    RedisConnectionPool* pool_;
    std::unique_ptr<RedisConnection> connection_;
  };

  explicit RedisConnectionPool(RedisConfig config);
  ~RedisConnectionPool();
  RedisConnectionPool(const RedisConnectionPool&) = delete;
  RedisConnectionPool& operator=(const RedisConnectionPool&) = delete;

  Lease Acquire();

  // Makes every connection (idle, leased, and future) stop retrying; used on shutdown so that
  // a process whose Redis is gone does not wait out the reconnect deadline.
  void Interrupt();

  const RedisConfig& config() const { return config_; }

 private:
  void Return(std::unique_ptr<RedisConnection> connection);

  const RedisConfig config_;
  std::mutex mutex_;
  std::condition_variable returned_;
  std::vector<std::unique_ptr<RedisConnection>> idle_;  // guarded by mutex_
  std::vector<RedisConnection*> all_;                   // guarded by mutex_; owned elsewhere
  int open_ = 0;                                        // guarded by mutex_
  bool interrupted_ = false;                            // guarded by mutex_
};

}  // namespace sgalign::redis

#include "service/redis/redis_connection_pool.h"

#include <algorithm>

namespace sgalign::redis {

RedisConnectionPool::Lease::~Lease() {
  if (connection_ != nullptr) pool_->Return(std::move(connection_));
}

RedisConnectionPool::RedisConnectionPool(RedisConfig config) : config_(std::move(config)) {}

RedisConnectionPool::~RedisConnectionPool() = default;

RedisConnectionPool::Lease RedisConnectionPool::Acquire() {
  std::unique_lock lock(mutex_);
  const int limit = std::max(1, config_.max_connections);
  returned_.wait(lock, [&] { return !idle_.empty() || open_ < limit; });
  if (!idle_.empty()) {
    std::unique_ptr<RedisConnection> connection = std::move(idle_.back());
    idle_.pop_back();
    return Lease(this, std::move(connection));
  }
  auto connection = std::make_unique<RedisConnection>(config_);
  if (interrupted_) connection->Interrupt();
  all_.push_back(connection.get());
  ++open_;
  return Lease(this, std::move(connection));
}

void RedisConnectionPool::Return(std::unique_ptr<RedisConnection> connection) {
  {
    std::lock_guard lock(mutex_);
    idle_.push_back(std::move(connection));
  }
  returned_.notify_one();
}

void RedisConnectionPool::Interrupt() {
  std::lock_guard lock(mutex_);
  interrupted_ = true;
  for (RedisConnection* connection : all_) connection->Interrupt();
}

}  // namespace sgalign::redis

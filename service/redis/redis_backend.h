// The Redis backend: start here. One Redis server holds the job queue (a Stream with a
// consumer group), the job records with their results, and the uploaded scenes, for any number
// of front ends and workers on any number of machines. docs/redis-backend.md has the data
// layout in Redis and the failure semantics.
//
//   auto backend = CreateRedisBackend(options);   // StatusOr<service::ServiceBackend>
//   sgalign::service::WorkerLoop loop(*backend, pipeline, &metrics, worker_options);
//
// Ownership: the three parts share one RedisConnectionPool, kept alive by the parts; the
// backend may be destroyed in any order after the front ends and worker loops using it.
// Thread-safety: that of the parts (all thread-safe). Connection loss: every call reconnects
// with backoff (RedisConfig::reconnect) and fails with UNAVAILABLE only after the deadline.
#pragma once

#include <memory>

#include "service/backend.h"
#include "service/redis/redis_config.h"
#include "service/redis/redis_connection_pool.h"
#include "service/redis/redis_job_queue.h"
#include "service/redis/redis_stores.h"

namespace sgalign::redis {

struct RedisBackendOptions {
  RedisConfig redis;
  RedisQueueOptions queue;
  RedisStoreOptions store;
};

// Connects (waiting up to the reconnect deadline for Redis to come up), checks the server
// version (>= 6.2) and creates the consumer group. Errors: UNAVAILABLE (no Redis),
// FAILED_PRECONDITION (too old, wrong password), INVALID_ARGUMENT (bad options).
StatusOr<service::ServiceBackend> CreateRedisBackend(const RedisBackendOptions& options);

// The same from the command-line form: redis://[:password@]host[:port][/db].
StatusOr<service::ServiceBackend> CreateRedisBackendFromUrl(std::string_view url,
                                                            RedisBackendOptions options = {});

}  // namespace sgalign::redis

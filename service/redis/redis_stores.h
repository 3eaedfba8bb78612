// The Redis backends of JobStore and SceneStore (service/store/job_store.h, scene_store.h).
// docs/redis-backend.md has the data layout; redis_store_lua.h has the scripts.
//
// JobStore: one hash per job (request and result included), changed only by Lua scripts so
// that each state change is one atomic step; Finish() writes the outcome only if the record is
// not terminal yet (first terminal write wins: a result written by two deliveries of one
// message is stored once). Terminal records, their part results and idempotency keys get a TTL
// (PEXPIRE result_ttl). Idempotency keys are SET inside the Create script, after the check, so
// two concurrent Create()s with one key make one job. WaitForChange() polls the record's
// version (every `wait_poll_initial`, growing to `wait_poll_max`).
// SceneStore: one string per scene with a TTL refreshed on Put() and Get(); an index of expiry
// times keeps Stats() (count, bytes) exact as scenes expire.
//
// Thread-safety: all methods may be called concurrently, from any number of processes; each
// call leases one pooled connection.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "service/redis/redis_connection_pool.h"
#include "service/redis/redis_reply.h"
#include "service/store/job_store.h"
#include "service/store/scene_store.h"

namespace sgalign::redis {

struct RedisStoreOptions {
  std::chrono::seconds result_ttl{24 * 3600};
  std::chrono::seconds scene_ttl{24 * 3600};
  std::int64_t max_scene_bytes = std::int64_t{8} << 30;  // RESOURCE_EXHAUSTED beyond
  std::chrono::milliseconds wait_poll_initial{10};
  std::chrono::milliseconds wait_poll_max{100};
  // Index entries a List() call examines at most (a filtered listing may return a short page
  // with a next_page_token).
  int list_scan_limit = 5000;
};

StatusOr<std::unique_ptr<service::JobStore>> CreateRedisJobStore(
    std::shared_ptr<RedisConnectionPool> pool, const RedisStoreOptions& options = {});

// A job record from the reply of HGETALL on its hash (a flat array of field, value), as Get()
// reads it; for scripts that return the record they wrote in the same atomic step.
StatusOr<service::JobRecord> JobRecordFromHashReply(const std::string& job_id,
                                                    const RedisReply& reply);

StatusOr<std::unique_ptr<service::SceneStore>> CreateRedisSceneStore(
    std::shared_ptr<RedisConnectionPool> pool, const RedisStoreOptions& options = {});

}  // namespace sgalign::redis

// The Redis JobAdmission (service/queue/job_admission.h): one Lua script (kAdmitJob) checks the
// idempotency key and the queue depth, then writes the record, the key and the first task's
// stream entry. Thread-safety: Admit() may be called concurrently. Ownership: `jobs` (the Redis
// JobStore of the same backend, used to read the admitted record back) must outlive it.
#pragma once

#include <memory>

#include "service/queue/job_admission.h"
#include "service/redis/redis_connection_pool.h"
#include "service/redis/redis_job_queue.h"

namespace sgalign::redis {

std::unique_ptr<service::JobAdmission> CreateRedisJobAdmission(
    std::shared_ptr<RedisConnectionPool> pool, const RedisQueueOptions& queue,
    service::JobStore& jobs);

}  // namespace sgalign::redis

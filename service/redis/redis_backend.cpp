#include "service/redis/redis_backend.h"

#include "service/redis/redis_job_admission.h"

namespace sgalign::redis {

StatusOr<service::ServiceBackend> CreateRedisBackend(const RedisBackendOptions& options) {
  auto pool = std::make_shared<RedisConnectionPool>(options.redis);
  service::ServiceBackend backend;
  SGALIGN_ASSIGN_OR_RETURN(backend.queue, CreateRedisJobQueue(pool, options.queue));
  SGALIGN_ASSIGN_OR_RETURN(backend.jobs, CreateRedisJobStore(pool, options.store));
  SGALIGN_ASSIGN_OR_RETURN(backend.scenes, CreateRedisSceneStore(pool, options.store));
  backend.admission = CreateRedisJobAdmission(pool, options.queue, *backend.jobs);
  return backend;
}

StatusOr<service::ServiceBackend> CreateRedisBackendFromUrl(std::string_view url,
                                                            RedisBackendOptions options) {
  SGALIGN_ASSIGN_OR_RETURN(options.redis.endpoint, ParseRedisUrl(url));
  return CreateRedisBackend(options);
}

}  // namespace sgalign::redis

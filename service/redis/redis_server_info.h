// Facts about the Redis server the backend needs before it starts.
#pragma once

#include "service/redis/redis_connection.h"

namespace sgalign::redis {

// "7.0.15" from INFO server.
StatusOr<std::string> RedisServerVersion(RedisConnection& connection);

// OK for Redis >= 6.2 (XAUTOCLAIM, GETEX); FAILED_PRECONDITION naming the version otherwise.
Status CheckRedisVersion(RedisConnection& connection);

}  // namespace sgalign::redis

#include "service/redis/redis_server_info.h"

#include <cstdio>
#include <tuple>

namespace sgalign::redis {

StatusOr<std::string> RedisServerVersion(RedisConnection& connection) {
  SGALIGN_ASSIGN_OR_RETURN(RedisReply reply, connection.Call({"INFO", "server"}));
  const std::string info = reply.AsString().value_or("");
  constexpr std::string_view kField = "redis_version:";
  const auto at = info.find(kField);
  if (at == std::string::npos) return Internal("redis INFO server has no redis_version");
  const auto start = at + kField.size();
  const auto end = info.find_first_of("\r\n", start);
  return info.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

Status CheckRedisVersion(RedisConnection& connection) {
  SGALIGN_ASSIGN_OR_RETURN(std::string version, RedisServerVersion(connection));
  int major = 0;
  int minor = 0;
  if (std::sscanf(version.c_str(), "%d.%d", &major, &minor) != 2) {
    return Internal("redis version '{}' is not MAJOR.MINOR...", version);
  }
  if (std::tie(major, minor) < std::make_tuple(6, 2)) {
    return FailedPrecondition("redis {} is too old: the queue needs Redis >= 6.2 (XAUTOCLAIM)",
                              version);
  }
  return Status::Ok();
}

}  // namespace sgalign::redis

#include "service/redis/redis_config.h"

#include <charconv>

namespace sgalign::redis {
namespace {

StatusOr<int> ParseBoundedInt(std::string_view text, int min, int max, std::string_view what,
                              std::string_view url) {
  int value = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || value < min || value > max) {
    return InvalidArgument("redis url '{}': {} '{}' is not an integer in [{}, {}]", url, what, text,
                           min, max);
  }
  return value;
}

}  // namespace

std::string RedisEndpoint::ToString() const { return fmt::format("{}:{}/{}", host, port, db); }

StatusOr<RedisEndpoint> ParseRedisUrl(std::string_view url) {
  constexpr std::string_view kScheme = "redis://";
  if (url.starts_with("rediss://")) {
    return InvalidArgument("redis url '{}': TLS (rediss://) is not supported by this build", url);
  }
  if (!url.starts_with(kScheme)) {
    return InvalidArgument("redis url '{}': expected redis://[:password@]host[:port][/db]", url);
  }
  std::string_view rest = url.substr(kScheme.size());
  RedisEndpoint endpoint;

  if (const auto at = rest.rfind('@'); at != std::string_view::npos) {
    std::string_view user_info = rest.substr(0, at);
    rest = rest.substr(at + 1);
    // Only the password matters to Redis' AUTH (ACL user names are not used here).
    const auto colon = user_info.find(':');
    endpoint.password =
        std::string(colon == std::string_view::npos ? user_info : user_info.substr(colon + 1));
  }

  std::string_view host_port = rest;
  if (const auto slash = rest.find('/'); slash != std::string_view::npos) {
    host_port = rest.substr(0, slash);
    std::string_view db = rest.substr(slash + 1);
    if (!db.empty()) {
      SGALIGN_ASSIGN_OR_RETURN(endpoint.db, ParseBoundedInt(db, 0, 65535, "database", url));
    }
  }
  if (const auto colon = host_port.rfind(':'); colon != std::string_view::npos) {
    SGALIGN_ASSIGN_OR_RETURN(endpoint.port,
                             ParseBoundedInt(host_port.substr(colon + 1), 1, 65535, "port", url));
    host_port = host_port.substr(0, colon);
  }
  if (host_port.empty()) return InvalidArgument("redis url '{}': empty host", url);
  endpoint.host = std::string(host_port);
  return endpoint;
}

}  // namespace sgalign::redis

#include "service/redis/redis_errors.h"

namespace sgalign::redis {

Status StatusFromErrorReply(const RedisReply& reply, std::string_view what) {
  const std::string_view code = reply.ErrorCode();
  std::string_view message(reply.str);
  if (message.size() > code.size()) message.remove_prefix(code.size() + 1);
  const auto make = [&](StatusCode status_code) {
    return Status(status_code, fmt::format("{}: {}", what, message));
  };
  // OOM: Redis reached its maxmemory and refuses writes; the request may be retried later.
  if (code == "QUEUE_FULL" || code == "STORE_FULL" || code == "OOM") {
    return make(StatusCode::kResourceExhausted);
  }
  if (code == "NOT_FOUND") return make(StatusCode::kNotFound);
  if (code == "TERMINAL") return make(StatusCode::kFailedPrecondition);
  if (code == "CONFLICT") return make(StatusCode::kAlreadyExists);
  if (code == "NOGROUP") return make(StatusCode::kUnavailable);
  return Internal("{}: redis answered {}", what, reply.str);
}

}  // namespace sgalign::redis

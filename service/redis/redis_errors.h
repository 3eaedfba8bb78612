// How error replies of the backend's Lua scripts become Status values. A script raises a
// domain error as "<CODE> <message>"; the codes are:
//   QUEUE_FULL -> RESOURCE_EXHAUSTED    STORE_FULL -> RESOURCE_EXHAUSTED
//   NOT_FOUND  -> NOT_FOUND             TERMINAL   -> FAILED_PRECONDITION
//   CONFLICT   -> ALREADY_EXISTS        NOGROUP (Redis' own, group lost) -> UNAVAILABLE
// Anything else is INTERNAL.
#pragma once

#include <string_view>

#include "service/redis/redis_reply.h"
#include "sgalign/core/status.h"

namespace sgalign::redis {

// `reply` must be an error reply; `what` names the operation for the message.
Status StatusFromErrorReply(const RedisReply& reply, std::string_view what);

}  // namespace sgalign::redis

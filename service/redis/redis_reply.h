// A Redis reply as a plain value, copied out of hiredis' reply tree so that no hiredis type
// leaks beyond service/redis/.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sgalign::redis {

struct RedisReply {
  enum class Type { kNil, kString, kStatus, kInteger, kArray, kError };

  Type type = Type::kNil;
  std::string str;                   // kString, kStatus, kError
  std::int64_t integer = 0;          // kInteger
  std::vector<RedisReply> elements;  // kArray

  bool is_nil() const { return type == Type::kNil; }
  bool is_error() const { return type == Type::kError; }
  bool is_array() const { return type == Type::kArray; }
  bool is_string() const { return type == Type::kString || type == Type::kStatus; }
  bool is_integer() const { return type == Type::kInteger; }

  // The string of a string/status reply; nullopt for nil or other types.
  std::optional<std::string> AsString() const;
  // The integer of an integer reply, or a string reply holding a decimal integer.
  std::optional<std::int64_t> AsInteger() const;
  // The first word of an error reply ("NOSCRIPT", "BUSYGROUP", "QUEUE_FULL"...); empty otherwise.
  std::string_view ErrorCode() const;

  // A short human-readable rendering for error messages (truncated).
  std::string Describe() const;

  static RedisReply Nil() { return {}; }
};

// A decimal integer (optional leading '-'), nullopt for anything else.
std::optional<std::int64_t> ParseInt64(std::string_view text);

}  // namespace sgalign::redis

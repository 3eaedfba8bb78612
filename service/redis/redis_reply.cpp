#include "service/redis/redis_reply.h"

#include <charconv>

#include <fmt/format.h>

namespace sgalign::redis {

std::optional<std::string> RedisReply::AsString() const {
  if (is_string()) return str;
  return std::nullopt;
}

std::optional<std::int64_t> ParseInt64(std::string_view text) {
  std::int64_t value = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

std::optional<std::int64_t> RedisReply::AsInteger() const {
  if (type == Type::kInteger) return integer;
  if (type == Type::kString) return ParseInt64(str);
  return std::nullopt;
}

std::string_view RedisReply::ErrorCode() const {
  if (type != Type::kError) return {};
  std::string_view view(str);
  return view.substr(0, view.find(' '));
}

std::string RedisReply::Describe() const {
  constexpr std::size_t kMaxChars = 120;
  auto clip = [](const std::string& s) {
    return s.size() <= kMaxChars ? s : s.substr(0, kMaxChars) + "...";
  };
  switch (type) {
    case Type::kNil:
      return "(nil)";
    case Type::kString:
      return fmt::format("\"{}\"", clip(str));
    case Type::kStatus:
      return clip(str);
    case Type::kError:
      return fmt::format("(error) {}", clip(str));
    case Type::kInteger:
      return fmt::format("(integer) {}", integer);
    case Type::kArray:
      return fmt::format("(array of {})", elements.size());
  }
  return "(unknown)";
}

}  // namespace sgalign::redis

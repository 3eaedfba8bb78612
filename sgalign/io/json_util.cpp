#include "sgalign/io/json_util.h"

#include <charconv>
#include <limits>
#include <string>

namespace sgalign::json_io {
namespace {

// Finds the deepest nesting of [ and { outside strings, stopping early past the limit. The
// parser itself is iterative, but values this deep serve no file format and cost memory.
int NestingDepth(std::string_view text) {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > kMaxJsonDepth) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace

StatusOr<Json> ParseJson(std::string_view text) {
  if (NestingDepth(text) > kMaxJsonDepth) {
    return InvalidArgument("JSON nested deeper than {} levels", kMaxJsonDepth);
  }
  try {
    return Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    return InvalidArgument("JSON syntax error: {}", e.what());
  } catch (const std::bad_alloc&) {
    return ResourceExhausted("out of memory while parsing JSON");
  }
}

std::string_view TypeName(const Json& j) { return j.type_name(); }

StatusOr<std::int32_t> ToInt32(const Json& j, std::string_view what) {
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
      return InvalidArgument("{}: {} does not fit a 32-bit integer", what, v);
    }
    return static_cast<std::int32_t>(v);
  }
  if (j.is_number_integer()) {
    const auto v = j.get<std::int64_t>();
    if (v < std::numeric_limits<std::int32_t>::min() ||
        v > std::numeric_limits<std::int32_t>::max()) {
      return InvalidArgument("{}: {} does not fit a 32-bit integer", what, v);
    }
    return static_cast<std::int32_t>(v);
  }
  return InvalidArgument("{}: expected an integer, found {}", what,
                         j.is_number() ? "a fractional number" : TypeName(j));
}

StatusOr<std::string> ToString(const Json& j, std::string_view what) {
  if (!j.is_string()) return InvalidArgument("{}: expected a string, found {}", what, TypeName(j));
  return j.get<std::string>();
}

StatusOr<std::vector<std::string>> ToStringList(const Json& j, std::string_view what) {
  if (!j.is_array()) {
    return InvalidArgument("{}: expected an array of strings, found {}", what, TypeName(j));
  }
  std::vector<std::string> out;
  out.reserve(j.size());
  for (const Json& item : j) {
    if (!item.is_string()) {
      return InvalidArgument("{}: expected an array of strings, found a {} in it", what,
                             TypeName(item));
    }
    out.push_back(item.get<std::string>());
  }
  return out;
}

StatusOr<std::vector<float>> ToFloats(const Json& j, std::size_t n, std::string_view what) {
  if (!j.is_array() || j.size() != n) {
    return InvalidArgument(
        "{}: expected an array of {} numbers, found {}", what, n,
        j.is_array() ? "an array of " + std::to_string(j.size()) : std::string(TypeName(j)));
  }
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!j[i].is_number()) {
      return InvalidArgument("{}: value {} is {}, not a number", what, i, TypeName(j[i]));
    }
    out[i] = static_cast<float>(j[i].get<double>());
  }
  return out;
}

StatusOr<Eigen::Vector3f> ToVector3f(const Json& j, std::string_view what) {
  SGALIGN_ASSIGN_OR_RETURN(std::vector<float> v, ToFloats(j, 3, what));
  return Eigen::Vector3f(v[0], v[1], v[2]);
}

StatusOr<Eigen::Matrix3f> ToMatrix3fRowMajor(const Json& j, std::string_view what) {
  SGALIGN_ASSIGN_OR_RETURN(std::vector<float> v, ToFloats(j, 9, what));
  Eigen::Matrix3f m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = v[static_cast<std::size_t>(3 * r + c)];
  }
  return m;
}

StatusOr<std::int32_t> ToInt32Loose(const Json& j, std::string_view what) {
  if (!j.is_string()) return ToInt32(j, what);
  const std::string s = j.get<std::string>();
  if (s.empty()) return 0;
  std::int32_t v = 0;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || ptr != end) {
    return InvalidArgument("{}: \"{}\" is not a 32-bit integer", what, s);
  }
  return v;
}

std::string Quote(std::string_view text) {
  return Json(std::string(text)).dump(-1, ' ', false, Json::error_handler_t::replace);
}

}  // namespace sgalign::json_io

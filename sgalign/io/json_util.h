// Helpers shared by the io module's JSON readers (project format and 3DSSG files): parsing with
// a nesting limit, typed field access with clear errors. Internal to the io module; every
// nlohmann exception stays inside these functions.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sgalign/core/status.h"

namespace sgalign::json_io {

using Json = nlohmann::json;

// Nesting deeper than this is refused before parsing (no valid file comes close).
inline constexpr int kMaxJsonDepth = 64;

// Parses a whole JSON text; INVALID_ARGUMENT with the position on a syntax error.
StatusOr<Json> ParseJson(std::string_view text);

// "object", "array", "string", "number", ...
std::string_view TypeName(const Json& j);

// An integer that fits int32 (JSON integers only, no fractions).
StatusOr<std::int32_t> ToInt32(const Json& j, std::string_view what);
// A JSON string.
StatusOr<std::string> ToString(const Json& j, std::string_view what);
// An array of strings.
StatusOr<std::vector<std::string>> ToStringList(const Json& j, std::string_view what);

// An array of exactly `n` numbers, as floats (a value beyond the float range becomes an
// infinity, which ValidateSceneGraph then rejects).
StatusOr<std::vector<float>> ToFloats(const Json& j, std::size_t n, std::string_view what);
// [x, y, z].
StatusOr<Eigen::Vector3f> ToVector3f(const Json& j, std::string_view what);
// Nine numbers, the matrix row by row.
StatusOr<Eigen::Matrix3f> ToMatrix3fRowMajor(const Json& j, std::string_view what);

// A string or a number, as 3DSSG files store ids and class numbers ("12" or 12); "" is 0.
StatusOr<std::int32_t> ToInt32Loose(const Json& j, std::string_view what);

// A JSON string quoted and escaped for output; invalid UTF-8 bytes are replaced.
std::string Quote(std::string_view text);

}  // namespace sgalign::json_io

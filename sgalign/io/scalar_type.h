// Fixed-size numeric types as they appear in binary PLY bodies and NumPy arrays, and decoding one
// value from raw bytes. Internal to the io module's readers.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>

namespace sgalign {

static_assert(std::endian::native == std::endian::little,
              "the io module's binary readers assume a little-endian host");

enum class ScalarType {
  kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64, kFloat32, kFloat64
};

constexpr std::size_t ScalarSize(ScalarType t) {
  switch (t) {
    case ScalarType::kInt8: case ScalarType::kUInt8: return 1;
    case ScalarType::kInt16: case ScalarType::kUInt16: return 2;
    case ScalarType::kInt32: case ScalarType::kUInt32: case ScalarType::kFloat32: return 4;
    case ScalarType::kInt64: case ScalarType::kUInt64: case ScalarType::kFloat64: return 8;
  }
  return 0;
}

constexpr bool IsFloatType(ScalarType t) {
  return t == ScalarType::kFloat32 || t == ScalarType::kFloat64;
}

// PLY type names, both spellings: char/int8, uchar/uint8, short/int16, ushort/uint16, int/int32,
// uint/uint32, float/float32, double/float64.
std::optional<ScalarType> PlyScalarType(std::string_view name);
std::string_view PlyTypeName(ScalarType t);  // the classic spelling: "float", "uchar", ...

namespace detail {
template <typename T>
inline T LoadRaw(const std::uint8_t* p, bool swap) {
  if (!swap) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
  }
  std::uint8_t b[sizeof(T)];
  for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = p[sizeof(T) - 1 - i];
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}
}  // namespace detail

// Decodes one value at p (ScalarSize(t) readable bytes), byte-swapping when `swap`.
inline double LoadScalar(const std::uint8_t* p, ScalarType t, bool swap) {
  using detail::LoadRaw;
  switch (t) {
    case ScalarType::kInt8: return static_cast<double>(static_cast<std::int8_t>(*p));
    case ScalarType::kUInt8: return static_cast<double>(*p);
    case ScalarType::kInt16: return static_cast<double>(LoadRaw<std::int16_t>(p, swap));
    case ScalarType::kUInt16: return static_cast<double>(LoadRaw<std::uint16_t>(p, swap));
    case ScalarType::kInt32: return static_cast<double>(LoadRaw<std::int32_t>(p, swap));
    case ScalarType::kUInt32: return static_cast<double>(LoadRaw<std::uint32_t>(p, swap));
    case ScalarType::kInt64: return static_cast<double>(LoadRaw<std::int64_t>(p, swap));
    case ScalarType::kUInt64: return static_cast<double>(LoadRaw<std::uint64_t>(p, swap));
    case ScalarType::kFloat32: return static_cast<double>(LoadRaw<float>(p, swap));
    case ScalarType::kFloat64: return LoadRaw<double>(p, swap);
  }
  return 0.0;
}

// Calls fn(i, value) for value i of a strided column: item i at first + i * stride. The type
// switch sits outside the loop, so each case is a tight loop over one type.
template <typename Fn>
void ForEachScalar(const std::uint8_t* first, std::size_t stride, std::size_t count, ScalarType t,
                   bool swap, Fn&& fn) {
  auto run = [&](auto tag) {
    using T = decltype(tag);
    const std::uint8_t* p = first;
    for (std::size_t i = 0; i < count; ++i, p += stride) {
      fn(i, static_cast<double>(detail::LoadRaw<T>(p, swap)));
    }
  };
  switch (t) {
    case ScalarType::kInt8: run(std::int8_t{}); break;
    case ScalarType::kUInt8: run(std::uint8_t{}); break;
    case ScalarType::kInt16: run(std::int16_t{}); break;
    case ScalarType::kUInt16: run(std::uint16_t{}); break;
    case ScalarType::kInt32: run(std::int32_t{}); break;
    case ScalarType::kUInt32: run(std::uint32_t{}); break;
    case ScalarType::kInt64: run(std::int64_t{}); break;
    case ScalarType::kUInt64: run(std::uint64_t{}); break;
    case ScalarType::kFloat32: run(float{}); break;
    case ScalarType::kFloat64: run(double{}); break;
  }
}

}  // namespace sgalign

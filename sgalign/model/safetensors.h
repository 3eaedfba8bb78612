// Safetensors files of float32 tensors: the model's weights format (docs/model-format.md).
//
// Layout: an 8-byte little-endian unsigned header length N, N bytes of JSON
//   {"<name>": {"dtype": "F32", "shape": [d0, d1, ...], "data_offsets": [begin, end]}, ...,
//    "__metadata__": {"<key>": "<string value>", ...}}
// then the tensors' raw little-endian bytes; offsets are relative to the first byte after the
// header. Only F32 is supported; any other dtype is refused by name (UNIMPLEMENTED).
//
// Reading checks everything against the bytes actually present before allocating: the header
// length, JSON syntax and types, each shape's element count against its byte range, ranges
// inside the data section, no two tensors overlapping, and the tensors covering the data
// section exactly (what the format's own reference reader requires). A truncated file or a
// header that lies gives DATA_LOSS or INVALID_ARGUMENT with a message naming the file and the
// tensor, never a crash and never a partly filled result.
//
// Thread-safety: no shared state; distinct objects may be used from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "sgalign/core/status.h"

namespace sgalign::model {

// A dense row-major float32 tensor.
struct FloatTensor {
  std::vector<std::int64_t> shape;  // empty for a scalar
  std::vector<float> values;        // product(shape) values, row-major

  std::int64_t num_elements() const;
};

struct SafetensorsFile {
  std::map<std::string, FloatTensor> tensors;         // by name
  std::map<std::string, std::string> metadata;        // "__metadata__"
};

// Largest header accepted (the format's own limit is 100 MB).
inline constexpr std::uint64_t kMaxSafetensorsHeaderBytes = 100'000'000;

StatusOr<SafetensorsFile> ParseSafetensors(std::span<const std::byte> bytes);
StatusOr<SafetensorsFile> ReadSafetensors(const std::filesystem::path& file);

// Tensors are written in name order, contiguous; the header is padded with spaces to a multiple
// of 8 bytes so that the data starts aligned. A tensor whose value count differs from its shape
// is INVALID_ARGUMENT. WriteSafetensors replaces the file atomically.
StatusOr<std::vector<std::byte>> SerializeSafetensors(const SafetensorsFile& contents);
Status WriteSafetensors(const std::filesystem::path& file, const SafetensorsFile& contents);

}  // namespace sgalign::model

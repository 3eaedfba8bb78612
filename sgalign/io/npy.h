// NumPy .npy files (format versions 1.0, 2.0 and 3.0): arrays of simple or structured dtypes,
// and the reference implementation's sub-scan dump data.npy (docs/file-formats.md).
//
// The header dict is parsed as the Python literal it is ('descr', 'fortran_order', 'shape').
// Readable: little-endian ('<'), byte-order-free ('|') and native ('=', little-endian hosts)
// numeric, bool, byte-string and void types, C order, simple or structured (a list of
// (name, type) tuples; padding fields included). Refused with a clear error: fortran order,
// big-endian multi-byte types, object dtypes, nested or sub-array fields, bad magic, a data
// size that disagrees with the shape (truncated or trailing bytes).
//
// Failure: a Status whose message starts with the file's path when a path is involved
// (NOT_FOUND, INVALID_ARGUMENT for a bad header, UNIMPLEMENTED for a valid but unsupported
// feature, DATA_LOSS for truncated data). Sizes are checked against the bytes present before
// anything is allocated. Writers replace the target atomically (file_io.h).
// Thread-safety: no shared state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sgalign/core/status.h"
#include "sgalign/io/labelled_cloud.h"

namespace sgalign {

// One field of a structured dtype. type is a NumPy type string such as "<f4" or "|u1"
// ('=' is reported as '<', one-byte numeric types as '|').
struct NpyField {
  std::string name;
  std::string type;
  std::size_t offset = 0;  // bytes from the start of an item
  std::size_t size = 0;    // bytes
};

struct NpyArray {
  std::string descr;              // simple dtype ("<f4"), or empty when structured
  std::vector<NpyField> fields;   // structured dtype, in file order; empty when simple
  std::vector<std::size_t> shape; // empty for a 0-d array (one item)
  std::size_t item_size = 0;      // bytes per item
  std::vector<std::uint8_t> data; // item_size * product(shape) bytes, C order, little-endian

  std::size_t num_items() const;
  const NpyField* FindField(std::string_view name) const;  // nullptr when absent
};

StatusOr<NpyArray> ReadNpy(const std::filesystem::path& file);
StatusOr<NpyArray> ParseNpy(std::span<const std::uint8_t> bytes);

// Writes an array. descr is a simple type string ("<f4", "|u1", "<i2", ...) or a structured
// dtype as NumPy prints it ("[('x', '<f4'), ('objectId', '<i2')]"); data must hold exactly
// item_size * product(shape) bytes. Writes format 1.0 (2.0 when the header needs it), header
// padded to a multiple of 64 bytes as NumPy does.
Status WriteNpy(const std::filesystem::path& file, std::string_view descr,
                const std::vector<std::size_t>& shape, std::span<const std::uint8_t> data);
Status WriteNpyFloat32(const std::filesystem::path& file, const std::vector<std::size_t>& shape,
                       std::span<const float> values);
Status WriteNpyInt32(const std::filesystem::path& file, const std::vector<std::size_t>& shape,
                     std::span<const std::int32_t> values);

// The reference implementation's data.npy: a 1-d structured array. Fields are found by name, in
// any order, extra fields ignored. Required: x, y, z (float) and objectId (integer); optional:
// red, green, blue (all three, integer), globalId (integer), NYU40, Eigen13, RIO27 (integer,
// 0..255). Label vectors of absent fields are left empty.
StatusOr<LabelledCloud> ReadSubscanNpy(const std::filesystem::path& file);
// As ReadSubscanNpy, from an array already read (ParseNpy); messages name no file.
StatusOr<LabelledCloud> SubscanFromNpy(const NpyArray& array);

// Writes exactly the reference dtype, in this order, shape (N,):
//   x, y, z '<f4'; red, green, blue '|u1'; objectId, globalId '<i2'; NYU40, Eigen13, RIO27 '|u1'.
// Missing colour or label vectors are written as zeros. Ids outside the int16 range and label
// vectors whose length differs from the point count are INVALID_ARGUMENT.
Status WriteSubscanNpy(const std::filesystem::path& file, const LabelledCloud& cloud);

}  // namespace sgalign

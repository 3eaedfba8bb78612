// Whole-file reads and crash-safe whole-file writes, shared by every loader and writer of the io
// module. Every error is a Status whose message starts with the file's path.
//
// Thread-safety: the functions hold no state; distinct files may be used from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "sgalign/core/status.h"

namespace sgalign {

// Default cap on the size of a file read into memory (larger files are refused as
// RESOURCE_EXHAUSTED rather than exhausting memory).
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{8} << 30;  // 8 GiB

// Reads the whole file. NOT_FOUND when it does not exist, UNAVAILABLE when it cannot be read,
// INVALID_ARGUMENT when it is not a regular file, RESOURCE_EXHAUSTED above max_bytes.
StatusOr<std::string> ReadFileBytes(const std::filesystem::path& file,
                                    std::uintmax_t max_bytes = kMaxInputFileBytes);

// Writes `bytes` to a temporary file in the same directory, flushes it to disk and renames it
// over `file`, so that readers see either the old content or the whole new one, never a part.
// The temporary file is removed on failure.
Status WriteFileAtomically(const std::filesystem::path& file, std::string_view bytes);

}  // namespace sgalign

#include "sgalign/model/safetensors.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "sgalign/io/file_io.h"

namespace sgalign::model {
namespace {

static_assert(std::endian::native == std::endian::little,
              "safetensors data is little-endian; a big-endian host would need byte swapping");

using nlohmann::json;

constexpr std::size_t kLengthPrefixBytes = 8;
constexpr std::string_view kMetadataKey = "__metadata__";

// One tensor's header entry, checked, before any data is copied.
struct TensorEntry {
  std::string name;
  std::vector<std::int64_t> shape;
  std::uint64_t begin = 0;
  std::uint64_t end = 0;
};

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string text = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += ", ";
    text += std::to_string(shape[i]);
  }
  return text + "]";
}

StatusOr<std::uint64_t> ReadUnsigned(const json& value, std::string_view what,
                                     std::string_view tensor) {
  if (!value.is_number_unsigned() && !(value.is_number_integer() && value.get<std::int64_t>() >= 0)) {
    return InvalidArgument("tensor '{}': {} must be a non-negative integer, got {}", tensor, what,
                           value.dump());
  }
  return value.get<std::uint64_t>();
}

StatusOr<TensorEntry> ParseEntry(const std::string& name, const json& entry,
                                 std::uint64_t data_bytes) {
  if (!entry.is_object()) return InvalidArgument("tensor '{}': header entry is not an object", name);
  TensorEntry out;
  out.name = name;

  const auto dtype = entry.find("dtype");
  if (dtype == entry.end() || !dtype->is_string()) {
    return InvalidArgument("tensor '{}': missing or non-string \"dtype\"", name);
  }
  if (dtype->get<std::string>() != "F32") {
    return Unimplemented("tensor '{}': dtype {} is not supported (only F32)", name,
                         dtype->get<std::string>());
  }

  const auto shape = entry.find("shape");
  if (shape == entry.end() || !shape->is_array()) {
    return InvalidArgument("tensor '{}': missing or non-array \"shape\"", name);
  }
  // Element count, checked against what the data section could hold so that neither the product
  // overflows nor a later allocation exceeds the file.
  const std::uint64_t max_elements = data_bytes / sizeof(float);
  std::uint64_t elements = 1;
  for (const json& dim : *shape) {
    SGALIGN_ASSIGN_OR_RETURN(const std::uint64_t d, ReadUnsigned(dim, "every shape entry", name));
    if (d > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      return InvalidArgument("tensor '{}': shape entry {} is too large", name, d);
    }
    out.shape.push_back(static_cast<std::int64_t>(d));
    if (d != 0 && elements > max_elements / d) {
      elements = max_elements + 1;  // more than the file can hold; reported below
    } else {
      elements *= d;
    }
  }

  const auto offsets = entry.find("data_offsets");
  if (offsets == entry.end() || !offsets->is_array() || offsets->size() != 2) {
    return InvalidArgument("tensor '{}': \"data_offsets\" must be [begin, end]", name);
  }
  SGALIGN_ASSIGN_OR_RETURN(out.begin, ReadUnsigned((*offsets)[0], "data_offsets[0]", name));
  SGALIGN_ASSIGN_OR_RETURN(out.end, ReadUnsigned((*offsets)[1], "data_offsets[1]", name));
  if (out.begin > out.end) {
    return InvalidArgument("tensor '{}': data_offsets [{}, {}] run backwards", name, out.begin,
                           out.end);
  }
  if (out.end > data_bytes) {
    return DataLoss("tensor '{}': data_offsets [{}, {}] extend past the {} data bytes present "
                    "(truncated file or wrong offsets)",
                    name, out.begin, out.end, data_bytes);
  }
  if (elements > max_elements || elements * sizeof(float) != out.end - out.begin) {
    return InvalidArgument("tensor '{}': shape {} (F32) does not match its {} data bytes", name,
                           ShapeText(out.shape), out.end - out.begin);
  }
  return out;
}

// The tensors must tile the data section: sorted by offset, each starts where the previous ended,
// the first at 0 and the last at the end.
Status CheckCoverage(std::vector<const TensorEntry*> entries, std::uint64_t data_bytes) {
  std::sort(entries.begin(), entries.end(), [](const TensorEntry* a, const TensorEntry* b) {
    return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
  });
  std::uint64_t expected = 0;
  const TensorEntry* previous = nullptr;
  for (const TensorEntry* e : entries) {
    if (e->begin < expected) {
      return InvalidArgument("tensors '{}' and '{}' overlap in the data section", previous->name,
                             e->name);
    }
    if (e->begin > expected) {
      return InvalidArgument("data bytes [{}, {}) belong to no tensor (before '{}')", expected,
                             e->begin, e->name);
    }
    expected = e->end;
    previous = e;
  }
  if (expected != data_bytes) {
    return InvalidArgument("the data section has {} bytes but the tensors cover {}", data_bytes,
                           expected);
  }
  return Status::Ok();
}

StatusOr<SafetensorsFile> ParseChecked(std::span<const std::byte> bytes) {
  if (bytes.size() < kLengthPrefixBytes) {
    return DataLoss("{} bytes is too short for a safetensors file (8-byte header length)",
                    bytes.size());
  }
  std::uint64_t header_bytes = 0;
  std::memcpy(&header_bytes, bytes.data(), sizeof(header_bytes));
  const std::uint64_t after_prefix = bytes.size() - kLengthPrefixBytes;
  if (header_bytes > kMaxSafetensorsHeaderBytes) {
    return InvalidArgument("header length {} exceeds the limit of {} bytes", header_bytes,
                           kMaxSafetensorsHeaderBytes);
  }
  if (header_bytes > after_prefix) {
    return DataLoss("header length {} exceeds the {} bytes after the length (truncated file)",
                    header_bytes, after_prefix);
  }
  const auto* header_begin = reinterpret_cast<const char*>(bytes.data() + kLengthPrefixBytes);
  const json header = json::parse(header_begin, header_begin + header_bytes, nullptr,
                                  /*allow_exceptions=*/false);
  if (header.is_discarded()) return InvalidArgument("header is not valid JSON");
  if (!header.is_object()) return InvalidArgument("header JSON is not an object");

  const std::uint64_t data_bytes = after_prefix - header_bytes;
  const std::byte* data = bytes.data() + kLengthPrefixBytes + header_bytes;

  SafetensorsFile out;
  std::vector<TensorEntry> entries;
  for (const auto& [key, value] : header.items()) {
    if (key == kMetadataKey) {
      if (!value.is_object()) return InvalidArgument("\"__metadata__\" is not an object");
      for (const auto& [meta_key, meta_value] : value.items()) {
        if (!meta_value.is_string()) {
          return InvalidArgument("metadata '{}' is not a string", meta_key);
        }
        out.metadata.emplace(meta_key, meta_value.get<std::string>());
      }
      continue;
    }
    SGALIGN_ASSIGN_OR_RETURN(TensorEntry entry, ParseEntry(key, value, data_bytes));
    entries.push_back(std::move(entry));
  }
  std::vector<const TensorEntry*> views;
  views.reserve(entries.size());
  for (const TensorEntry& e : entries) views.push_back(&e);
  SGALIGN_RETURN_IF_ERROR(CheckCoverage(std::move(views), data_bytes));

  for (TensorEntry& e : entries) {
    FloatTensor tensor;
    tensor.shape = std::move(e.shape);
    tensor.values.resize((e.end - e.begin) / sizeof(float));
    if (!tensor.values.empty()) {
      std::memcpy(tensor.values.data(), data + e.begin, e.end - e.begin);
    }
    out.tensors.emplace(e.name, std::move(tensor));
  }
  return out;
}

}  // namespace

std::int64_t FloatTensor::num_elements() const {
  std::int64_t n = 1;
  for (const std::int64_t d : shape) n *= d;
  return n;
}

StatusOr<SafetensorsFile> ParseSafetensors(std::span<const std::byte> bytes) {
  // nlohmann::json only throws from the accessors used above after their types were checked;
  // the catch keeps any exception from leaving the module all the same.
  try {
    return ParseChecked(bytes);
  } catch (const std::exception& e) {
    return InvalidArgument("malformed header: {}", e.what());
  }
}

StatusOr<SafetensorsFile> ReadSafetensors(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(file));
  StatusOr<SafetensorsFile> parsed = ParseSafetensors(
      std::span<const std::byte>(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size()));
  if (!parsed.ok()) return parsed.status().WithContext(file.string());
  return parsed;
}

StatusOr<std::vector<std::byte>> SerializeSafetensors(const SafetensorsFile& contents) {
  try {
    json header = json::object();
    std::uint64_t offset = 0;
    for (const auto& [name, tensor] : contents.tensors) {
      if (name == kMetadataKey) return InvalidArgument("'{}' cannot name a tensor", name);
      for (const std::int64_t d : tensor.shape) {
        if (d < 0) return InvalidArgument("tensor '{}': negative shape entry {}", name, d);
      }
      if (tensor.num_elements() != static_cast<std::int64_t>(tensor.values.size())) {
        return InvalidArgument("tensor '{}': shape {} holds {} values, not {}", name,
                               ShapeText(tensor.shape), tensor.num_elements(),
                               tensor.values.size());
      }
      const std::uint64_t size = tensor.values.size() * sizeof(float);
      header[name] = {{"dtype", "F32"}, {"shape", tensor.shape},
                      {"data_offsets", {offset, offset + size}}};
      offset += size;
    }
    if (!contents.metadata.empty()) {
      json metadata = json::object();
      for (const auto& [key, value] : contents.metadata) metadata[key] = value;
      header[std::string(kMetadataKey)] = std::move(metadata);
    }
    std::string text = header.dump();
    text.append((8 - text.size() % 8) % 8, ' ');

    std::vector<std::byte> out(kLengthPrefixBytes + text.size() + offset);
    const std::uint64_t header_bytes = text.size();
    std::memcpy(out.data(), &header_bytes, sizeof(header_bytes));
    std::memcpy(out.data() + kLengthPrefixBytes, text.data(), text.size());
    std::byte* data = out.data() + kLengthPrefixBytes + text.size();
    for (const auto& [name, tensor] : contents.tensors) {
      const std::size_t size = tensor.values.size() * sizeof(float);
      if (size > 0) std::memcpy(data, tensor.values.data(), size);
      data += size;
    }
    return out;
  } catch (const std::exception& e) {  // invalid UTF-8 in a name or metadata value
    return InvalidArgument("cannot serialise the safetensors header: {}", e.what());
  }
}

Status WriteSafetensors(const std::filesystem::path& file, const SafetensorsFile& contents) {
  StatusOr<std::vector<std::byte>> bytes = SerializeSafetensors(contents);
  if (!bytes.ok()) return bytes.status().WithContext(file.string());
  return WriteFileAtomically(
      file, std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
}

}  // namespace sgalign::model

#include "sgalign/io/ply.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "sgalign/io/file_io.h"
#include "sgalign/io/scalar_type.h"

namespace sgalign {
namespace {

// ---------------------------------------------------------------------------------------------
// Header

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyProperty {
  std::string name;
  ScalarType type = ScalarType::kFloat32;  // the item type for a list
  bool is_list = false;
  ScalarType count_type = ScalarType::kUInt8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;  // first byte after the "end_header" line
};

constexpr std::size_t kMaxHeaderBytes = 1 << 20;

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

StatusOr<std::uint64_t> ParseCount(std::string_view word) {
  std::uint64_t value = 0;
  const char* end = word.data() + word.size();
  auto [ptr, ec] = std::from_chars(word.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    return InvalidArgument("bad element count '{}' (expected a non-negative integer)", word);
  }
  return value;
}

StatusOr<PlyHeader> ParsePlyHeader(std::string_view bytes) {
  PlyHeader header;
  std::size_t pos = 0;
  int line_no = 0;
  bool have_format = false;
  bool done = false;
  while (!done) {
    if (pos >= bytes.size() || pos > kMaxHeaderBytes) {
      return InvalidArgument("PLY header has no end_header line{}",
                             pos > kMaxHeaderBytes ? " within its first 1 MiB" : "");
    }
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) {
      return InvalidArgument("PLY header has no end_header line");
    }
    std::string_view line = bytes.substr(pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = eol + 1;
    ++line_no;
    const auto words = SplitWords(line);
    if (line_no == 1) {
      if (words.size() != 1 || words[0] != "ply") {
        return InvalidArgument("not a PLY file (the first line is not 'ply')");
      }
      continue;
    }
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (words.size() != 3) return InvalidArgument("header line {}: bad format line", line_no);
      if (words[1] == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        return InvalidArgument("header line {}: unknown PLY format '{}'", line_no, words[1]);
      }
      have_format = true;
    } else if (key == "element") {
      if (words.size() != 3) return InvalidArgument("header line {}: bad element line", line_no);
      auto count = ParseCount(words[2]);
      if (!count.ok()) return count.status().WithContext(fmt::format("header line {}", line_no));
      header.elements.push_back({std::string(words[1]), *count, {}});
    } else if (key == "property") {
      if (header.elements.empty()) {
        return InvalidArgument("header line {}: property before any element", line_no);
      }
      PlyProperty prop;
      if (words.size() == 5 && words[1] == "list") {
        auto count_type = PlyScalarType(words[2]);
        auto item_type = PlyScalarType(words[3]);
        if (!count_type || !item_type) {
          return InvalidArgument("header line {}: unknown list type in '{}'", line_no, line);
        }
        if (IsFloatType(*count_type)) {
          return InvalidArgument("header line {}: list count type must be an integer type",
                                 line_no);
        }
        prop = {std::string(words[4]), *item_type, true, *count_type};
      } else if (words.size() == 3) {
        auto type = PlyScalarType(words[1]);
        if (!type) {
          return InvalidArgument("header line {}: unknown property type '{}'", line_no, words[1]);
        }
        prop = {std::string(words[2]), *type, false, ScalarType::kUInt8};
      } else {
        return InvalidArgument("header line {}: bad property line '{}'", line_no, line);
      }
      header.elements.back().properties.push_back(std::move(prop));
    } else if (key == "end_header") {
      done = true;
    } else {
      return InvalidArgument("header line {}: unknown keyword '{}'", line_no, key);
    }
  }
  if (!have_format) return InvalidArgument("PLY header has no format line");
  header.body_offset = pos;
  return header;
}

// ---------------------------------------------------------------------------------------------
// The vertex columns the readers decode

enum Slot : int {
  kX, kY, kZ, kRed, kGreen, kBlue, kObjectId, kGlobalId, kNyu40, kEigen13, kRio27, kNumSlots
};
constexpr std::array<std::string_view, kNumSlots> kSlotNames = {
    "x", "y", "z", "red", "green", "blue", "objectId", "globalId", "NYU40", "Eigen13", "RIO27"};

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

int SlotOf(std::string_view name) {
  const std::string n = Lower(name);
  if (n == "x") return kX;
  if (n == "y") return kY;
  if (n == "z") return kZ;
  if (n == "red" || n == "r" || n == "diffuse_red") return kRed;
  if (n == "green" || n == "g" || n == "diffuse_green") return kGreen;
  if (n == "blue" || n == "b" || n == "diffuse_blue") return kBlue;
  if (n == "objectid") return kObjectId;
  if (n == "globalid") return kGlobalId;
  if (n == "nyu40") return kNyu40;
  if (n == "eigen13") return kEigen13;
  if (n == "rio27") return kRio27;
  return -1;
}

// Where each slot's value comes from in a vertex record.
struct VertexLayout {
  std::array<int, kNumSlots> property{};  // index into the element's properties, or -1
  std::array<ScalarType, kNumSlots> type{};
  bool has(int slot) const { return property[static_cast<std::size_t>(slot)] >= 0; }
  bool colour() const { return has(kRed) && has(kGreen) && has(kBlue); }
};

StatusOr<VertexLayout> MakeVertexLayout(const PlyElement& vertex) {
  VertexLayout layout;
  layout.property.fill(-1);
  for (std::size_t i = 0; i < vertex.properties.size(); ++i) {
    const PlyProperty& p = vertex.properties[i];
    const int slot = SlotOf(p.name);
    if (slot < 0) continue;
    const auto s = static_cast<std::size_t>(slot);
    if (p.is_list) return InvalidArgument("vertex property {} is a list", p.name);
    if (layout.property[s] >= 0) {
      return InvalidArgument("vertex property {} appears twice", kSlotNames[s]);
    }
    layout.property[s] = static_cast<int>(i);
    layout.type[s] = p.type;
  }
  for (int slot : {kX, kY, kZ}) {
    if (!layout.has(slot)) {
      return InvalidArgument("vertex element has no '{}' property",
                             kSlotNames[static_cast<std::size_t>(slot)]);
    }
  }
  return layout;
}

std::uint8_t ColourByte(double v, bool float_type) {
  if (float_type) v *= 255.0;
  if (!(v > 0.0)) return 0;  // also NaN
  if (v >= 255.0) return 255;
  return static_cast<std::uint8_t>(std::lround(v));
}

bool IsInt32(double v) {
  return v >= std::numeric_limits<std::int32_t>::min() &&
         v <= std::numeric_limits<std::int32_t>::max() && v == std::floor(v);
}

bool IsClassByte(double v) { return v >= 0.0 && v <= 255.0 && v == std::floor(v); }

Status BadLabel(std::size_t i, int slot, double v) {
  const bool id = slot == kObjectId || slot == kGlobalId;
  return InvalidArgument("vertex {}: {} {} is not {}", i, kSlotNames[static_cast<std::size_t>(slot)],
                         v, id ? "a 32-bit integer" : "an integer in 0..255");
}

// Receives decoded vertex values, record by record or column by column, and stores them,
// converting and checking label values.
class VertexSink {
 public:
  VertexSink(const VertexLayout& layout, std::size_t count) : layout_(layout) {
    out_.points.xyz.resize(count);
    if (layout.colour()) out_.points.rgb.resize(count);
    if (layout.has(kObjectId)) out_.object_id.resize(count);
    if (layout.has(kGlobalId)) out_.global_id.resize(count);
    if (layout.has(kNyu40)) out_.nyu40.resize(count);
    if (layout.has(kEigen13)) out_.eigen13.resize(count);
    if (layout.has(kRio27)) out_.rio27.resize(count);
  }

  // values[slot] holds the decoded value of every slot present in the layout.
  Status Store(std::size_t i, const std::array<double, kNumSlots>& values) {
    for (int slot = 0; slot < kNumSlots; ++slot) {
      if (!layout_.has(slot)) continue;
      const double v = values[static_cast<std::size_t>(slot)];
      if (!StoreValue(slot, i, v)) return BadLabel(i, slot, v);
    }
    return Status::Ok();
  }

  // Stores the whole column of one slot: value i at first + i * stride.
  Status StoreColumn(int slot, const std::uint8_t* first, std::size_t stride, bool swap) {
    const std::size_t none = std::numeric_limits<std::size_t>::max();
    std::size_t bad = none;
    double bad_value = 0;
    const ScalarType type = layout_.type[static_cast<std::size_t>(slot)];
    ForEachScalar(first, stride, out_.points.size(), type, swap, [&](std::size_t i, double v) {
      if (!StoreValue(slot, i, v) && bad == none) {
        bad = i;
        bad_value = v;
      }
    });
    return bad == none ? Status::Ok() : BadLabel(bad, slot, bad_value);
  }

  LabelledCloud Take() { return std::move(out_); }

 private:
  // False when v is not a valid value of a label slot.
  bool StoreValue(int slot, std::size_t i, double v) {
    switch (slot) {
      case kX: case kY: case kZ:
        out_.points.xyz[i][slot - kX] = static_cast<float>(v);
        return true;
      case kRed: case kGreen: case kBlue:
        if (!out_.points.rgb.empty()) {
          out_.points.rgb[i][static_cast<std::size_t>(slot - kRed)] =
              ColourByte(v, IsFloatType(layout_.type[static_cast<std::size_t>(slot)]));
        }
        return true;
      case kObjectId: case kGlobalId:
        if (!IsInt32(v)) return false;
        (slot == kObjectId ? out_.object_id : out_.global_id)[i] = static_cast<std::int32_t>(v);
        return true;
      default: {
        if (!IsClassByte(v)) return false;
        auto& out = slot == kNyu40 ? out_.nyu40 : slot == kEigen13 ? out_.eigen13 : out_.rio27;
        out[i] = static_cast<std::uint8_t>(v);
        return true;
      }
    }
  }

  const VertexLayout& layout_;
  LabelledCloud out_;
};

// ---------------------------------------------------------------------------------------------
// Binary bodies

bool FixedSize(const PlyElement& e, std::size_t* stride) {
  std::size_t s = 0;
  for (const PlyProperty& p : e.properties) {
    if (p.is_list) return false;
    s += ScalarSize(p.type);
  }
  *stride = s;
  return true;
}

// Advances *pos over one record of `e`, decoding the properties listed in `slot_of_property`
// (slot index or -1 per property) into values. False when the record runs past `size`.
StatusOr<bool> WalkBinaryRecord(const PlyElement& e, const std::uint8_t* data, std::size_t size,
                                std::size_t* pos, bool swap, const std::vector<int>* slot_of_property,
                                std::array<double, kNumSlots>* values) {
  for (std::size_t k = 0; k < e.properties.size(); ++k) {
    const PlyProperty& p = e.properties[k];
    if (p.is_list) {
      const std::size_t csize = ScalarSize(p.count_type);
      if (size - *pos < csize) return false;
      const double n = LoadScalar(data + *pos, p.count_type, swap);
      *pos += csize;
      if (n < 0) return InvalidArgument("element {}: negative list length {}", e.name, n);
      const auto items = static_cast<std::uint64_t>(n);
      const std::uint64_t bytes = items * ScalarSize(p.type);  // items < 2^32: no overflow
      if (size - *pos < bytes) return false;
      *pos += static_cast<std::size_t>(bytes);
      continue;
    }
    const std::size_t s = ScalarSize(p.type);
    if (size - *pos < s) return false;
    if (slot_of_property != nullptr) {
      const int slot = (*slot_of_property)[k];
      if (slot >= 0) (*values)[static_cast<std::size_t>(slot)] = LoadScalar(data + *pos, p.type, swap);
    }
    *pos += s;
  }
  return true;
}

Status SkipBinaryElement(const PlyElement& e, const std::uint8_t* data, std::size_t size,
                         std::size_t* pos, bool swap) {
  std::size_t stride = 0;
  if (FixedSize(e, &stride)) {
    std::uint64_t need = 0;
    if (__builtin_mul_overflow(e.count, stride, &need) || need > size - *pos) {
      return DataLoss("truncated binary body: expected {} x {} bytes of {} data, found {}",
                      e.count, stride, e.name, size - *pos);
    }
    *pos += static_cast<std::size_t>(need);
    return Status::Ok();
  }
  for (std::uint64_t r = 0; r < e.count; ++r) {
    SGALIGN_ASSIGN_OR_RETURN(bool complete, WalkBinaryRecord(e, data, size, pos, swap, nullptr,
                                                             nullptr));
    if (!complete) {
      return DataLoss("truncated binary body: {} record {} of {} runs past the end of the file",
                      e.name, r, e.count);
    }
  }
  return Status::Ok();
}

StatusOr<LabelledCloud> DecodeBinaryVertices(const PlyElement& e, const VertexLayout& layout,
                                             const std::uint8_t* data, std::size_t size,
                                             std::size_t pos, bool swap) {
  std::vector<int> slot_of_property(e.properties.size(), -1);
  for (int s = 0; s < kNumSlots; ++s) {
    const int p = layout.property[static_cast<std::size_t>(s)];
    if (p >= 0) slot_of_property[static_cast<std::size_t>(p)] = s;
  }
  std::array<double, kNumSlots> values{};
  std::size_t stride = 0;
  if (FixedSize(e, &stride)) {
    std::uint64_t need = 0;
    const bool overflow = __builtin_mul_overflow(e.count, stride, &need);
    if (overflow || need > size - pos) {
      return DataLoss("truncated binary body: expected {} bytes of vertex data, found {}",
                      overflow ? fmt::format("{} x {}", e.count, stride) : fmt::format("{}", need),
                      size - pos);
    }
    // Column by column: each decoded property at its offset within the record.
    VertexSink sink(layout, static_cast<std::size_t>(e.count));
    std::size_t offset = 0;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      if (slot_of_property[k] >= 0) {
        SGALIGN_RETURN_IF_ERROR(sink.StoreColumn(slot_of_property[k], data + pos + offset, stride, swap));
      }
      offset += ScalarSize(e.properties[k].type);
    }
    return sink.Take();
  }
  // Records with list properties: walk one by one; each takes at least one byte.
  if (e.count > size - pos) {
    return DataLoss("truncated binary body: {} vertices cannot fit in {} bytes", e.count,
                    size - pos);
  }
  const auto count = static_cast<std::size_t>(e.count);
  VertexSink sink(layout, count);
  for (std::size_t i = 0; i < count; ++i) {
    SGALIGN_ASSIGN_OR_RETURN(bool complete,
                             WalkBinaryRecord(e, data, size, &pos, swap, &slot_of_property, &values));
    if (!complete) {
      return DataLoss("truncated binary body: vertex {} of {} runs past the end of the file", i,
                      count);
    }
    SGALIGN_RETURN_IF_ERROR(sink.Store(i, values));
  }
  return sink.Take();
}

// ---------------------------------------------------------------------------------------------
// ASCII bodies

class AsciiTokens {
 public:
  explicit AsciiTokens(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}

  bool Next(std::string_view* token) {
    while (p_ < end_ && IsSpace(*p_)) ++p_;
    if (p_ == end_) return false;
    const char* start = p_;
    while (p_ < end_ && !IsSpace(*p_)) ++p_;
    *token = std::string_view(start, static_cast<std::size_t>(p_ - start));
    return true;
  }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
  const char* p_;
  const char* end_;
};

std::optional<double> ParseNumber(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double v = 0;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, v);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return v;
}

// Reads one record of `e`; decodes the properties that have a slot.
Status ReadAsciiRecord(const PlyElement& e, std::uint64_t r, AsciiTokens* tokens,
                       const std::vector<int>* slot_of_property,
                       std::array<double, kNumSlots>* values) {
  std::string_view tok;
  for (std::size_t k = 0; k < e.properties.size(); ++k) {
    const PlyProperty& p = e.properties[k];
    if (!tokens->Next(&tok)) {
      return DataLoss("truncated ascii body: {} {} of {} is incomplete", e.name, r, e.count);
    }
    const auto v = ParseNumber(tok);
    if (!v) {
      return InvalidArgument("{} {}: property {}: '{}' is not a number", e.name, r, p.name, tok);
    }
    if (p.is_list) {
      if (!(*v >= 0) || *v != std::floor(*v)) {
        return InvalidArgument("{} {}: bad list length '{}'", e.name, r, tok);
      }
      for (double n = 0; n < *v; ++n) {
        if (!tokens->Next(&tok)) {
          return DataLoss("truncated ascii body: {} {} of {} is incomplete", e.name, r, e.count);
        }
      }
      continue;
    }
    if (slot_of_property != nullptr && (*slot_of_property)[k] >= 0) {
      (*values)[static_cast<std::size_t>((*slot_of_property)[k])] = *v;
    }
  }
  return Status::Ok();
}

StatusOr<LabelledCloud> DecodeAscii(const PlyHeader& header, std::size_t vertex_index,
                                    const VertexLayout& layout, std::string_view body) {
  AsciiTokens tokens(body);
  for (std::size_t k = 0; k < vertex_index; ++k) {
    const PlyElement& e = header.elements[k];
    if (e.properties.empty()) continue;  // records of no values: nothing to skip
    for (std::uint64_t r = 0; r < e.count; ++r) {
      SGALIGN_RETURN_IF_ERROR(ReadAsciiRecord(e, r, &tokens, nullptr, nullptr));
    }
  }
  const PlyElement& e = header.elements[vertex_index];
  // Every vertex takes at least one character and a separator per property.
  const std::uint64_t max_vertices = tokens.remaining() / (2 * e.properties.size()) + 1;
  if (e.count > max_vertices) {
    return DataLoss("truncated ascii body: the header says {} vertices, the body holds at most {}",
                    e.count, max_vertices);
  }
  std::vector<int> slot_of_property(e.properties.size(), -1);
  for (int s = 0; s < kNumSlots; ++s) {
    const int p = layout.property[static_cast<std::size_t>(s)];
    if (p >= 0) slot_of_property[static_cast<std::size_t>(p)] = s;
  }
  const auto count = static_cast<std::size_t>(e.count);
  VertexSink sink(layout, count);
  std::array<double, kNumSlots> values{};
  for (std::size_t i = 0; i < count; ++i) {
    SGALIGN_RETURN_IF_ERROR(ReadAsciiRecord(e, i, &tokens, &slot_of_property, &values));
    SGALIGN_RETURN_IF_ERROR(sink.Store(i, values));
  }
  return sink.Take();
}

StatusOr<LabelledCloud> DecodePly(std::string_view bytes) {
  SGALIGN_ASSIGN_OR_RETURN(PlyHeader header, ParsePlyHeader(bytes));
  std::optional<std::size_t> vertex_index;
  for (std::size_t k = 0; k < header.elements.size(); ++k) {
    if (header.elements[k].name == "vertex") {
      if (vertex_index) return InvalidArgument("PLY header has two vertex elements");
      vertex_index = k;
    }
  }
  if (!vertex_index) return InvalidArgument("PLY header has no vertex element");
  const PlyElement& vertex = header.elements[*vertex_index];
  SGALIGN_ASSIGN_OR_RETURN(VertexLayout layout, MakeVertexLayout(vertex));
  if (header.format == PlyFormat::kAscii) {
    return DecodeAscii(header, *vertex_index, layout, bytes.substr(header.body_offset));
  }
  const bool swap = header.format == PlyFormat::kBinaryBigEndian;
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  std::size_t pos = header.body_offset;
  for (std::size_t k = 0; k < *vertex_index; ++k) {
    SGALIGN_RETURN_IF_ERROR(SkipBinaryElement(header.elements[k], data, bytes.size(), &pos, swap));
  }
  return DecodeBinaryVertices(vertex, layout, data, bytes.size(), pos, swap);
}

// ---------------------------------------------------------------------------------------------
// Writing

// One vertex property to write and where its values come from.
struct OutColumn {
  std::string_view name;
  ScalarType type;      // kFloat32, kUInt8 or kUInt16
  const float* f32 = nullptr;          // value i at f32[i * stride]
  const std::uint8_t* u8 = nullptr;    // value i at u8[i * stride]
  const std::int32_t* i32 = nullptr;   // value i at i32[i]
  std::size_t stride = 1;
};

void AppendBinary(std::string* out, const OutColumn& c, std::size_t i) {
  if (c.f32 != nullptr) {
    const float v = c.f32[i * c.stride];
    out->append(reinterpret_cast<const char*>(&v), sizeof v);
  } else if (c.u8 != nullptr) {
    out->push_back(static_cast<char>(c.u8[i * c.stride]));
  } else if (c.type == ScalarType::kUInt16) {
    const auto v = static_cast<std::uint16_t>(c.i32[i]);
    out->append(reinterpret_cast<const char*>(&v), sizeof v);
  } else if (c.type == ScalarType::kUInt8) {
    out->push_back(static_cast<char>(static_cast<std::uint8_t>(c.i32[i])));
  }
}

void AppendAscii(std::string* out, const OutColumn& c, std::size_t i) {
  auto it = std::back_inserter(*out);
  if (c.f32 != nullptr) {
    fmt::format_to(it, "{}", c.f32[i * c.stride]);  // shortest text that reads back exactly
  } else if (c.u8 != nullptr) {
    fmt::format_to(it, "{}", static_cast<unsigned>(c.u8[i * c.stride]));
  } else {
    fmt::format_to(it, "{}", c.i32[i]);
  }
}

std::string EncodePly(const std::vector<OutColumn>& columns, std::size_t count, PlyEncoding enc) {
  std::string out;
  std::size_t stride = 0;
  for (const OutColumn& c : columns) stride += ScalarSize(c.type);
  out.reserve(256 + (enc == PlyEncoding::kAscii ? count * columns.size() * 10 : count * stride));
  auto it = std::back_inserter(out);
  fmt::format_to(it, "ply\nformat {} 1.0\ncomment written by sgalign\nelement vertex {}\n",
                 enc == PlyEncoding::kAscii ? "ascii" : "binary_little_endian", count);
  for (const OutColumn& c : columns) {
    fmt::format_to(it, "property {} {}\n", PlyTypeName(c.type), c.name);
  }
  out += "end_header\n";
  for (std::size_t i = 0; i < count; ++i) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      if (enc == PlyEncoding::kAscii) {
        if (k > 0) out.push_back(' ');
        AppendAscii(&out, columns[k], i);
      } else {
        AppendBinary(&out, columns[k], i);
      }
    }
    if (enc == PlyEncoding::kAscii) out.push_back('\n');
  }
  return out;
}

void AddPointColumns(const PointCloud& cloud, std::vector<OutColumn>* columns) {
  const float* xyz = cloud.xyz.empty() ? nullptr : cloud.xyz.front().data();
  static const float kNoFloat = 0.0F;
  if (xyz == nullptr) xyz = &kNoFloat;  // count is 0: never read
  columns->push_back({"x", ScalarType::kFloat32, xyz, nullptr, nullptr, 3});
  columns->push_back({"y", ScalarType::kFloat32, xyz + 1, nullptr, nullptr, 3});
  columns->push_back({"z", ScalarType::kFloat32, xyz + 2, nullptr, nullptr, 3});
  if (cloud.has_color()) {
    const std::uint8_t* rgb = cloud.rgb.front().data();
    columns->push_back({"red", ScalarType::kUInt8, nullptr, rgb, nullptr, 3});
    columns->push_back({"green", ScalarType::kUInt8, nullptr, rgb + 1, nullptr, 3});
    columns->push_back({"blue", ScalarType::kUInt8, nullptr, rgb + 2, nullptr, 3});
  }
}

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "packed xyz expected");
static_assert(sizeof(Rgb) == 3, "packed rgb expected");

Status CheckColours(const PointCloud& cloud) {
  if (cloud.has_color() && cloud.rgb.size() != cloud.xyz.size()) {
    return InvalidArgument("{} colours for {} points", cloud.rgb.size(), cloud.xyz.size());
  }
  return Status::Ok();
}

}  // namespace

StatusOr<LabelledCloud> ParsePlyVertices(std::string_view bytes) { return DecodePly(bytes); }

StatusOr<LabelledCloud> ReadPlyVertices(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(std::string bytes, ReadFileBytes(file));
  auto cloud = ParsePlyVertices(bytes);
  if (!cloud.ok()) return cloud.status().WithContext(file.string());
  return cloud;
}

StatusOr<PointCloud> ReadPointCloudPly(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(LabelledCloud cloud, ReadPlyVertices(file));
  return std::move(cloud.points);
}

StatusOr<LabelledCloud> ReadLabelledPly(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(LabelledCloud cloud, ReadPlyVertices(file));
  if (cloud.object_id.empty() && !cloud.points.empty()) {
    return InvalidArgument("{}: not a labelled PLY: the vertex element has no objectId property",
                           file.string());
  }
  return cloud;
}

Status WritePointCloudPly(const std::filesystem::path& file, const PointCloud& cloud,
                          PlyEncoding enc) {
  SGALIGN_RETURN_IF_ERROR(CheckColours(cloud).WithContext(file.string()));
  std::vector<OutColumn> columns;
  AddPointColumns(cloud, &columns);
  return WriteFileAtomically(file, EncodePly(columns, cloud.size(), enc));
}

Rgb PartColour(std::size_t index) {
  // Hue advances by the golden angle, so neighbouring parts differ strongly; saturation and value
  // alternate so that parts whose hues come close again still differ in brightness.
  const double hue = std::fmod(static_cast<double>(index) * 137.50776405, 360.0) / 60.0;
  const double s = (index % 2 == 0) ? 0.85 : 0.60;
  const double v = ((index / 2) % 2 == 0) ? 0.95 : 0.75;
  const double c = v * s;
  const double x = c * (1.0 - std::abs(std::fmod(hue, 2.0) - 1.0));
  const double m = v - c;
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(hue)) {
    case 0: r = c; g = x; break;
    case 1: r = x; g = c; break;
    case 2: g = c; b = x; break;
    case 3: g = x; b = c; break;
    case 4: r = x; b = c; break;
    default: r = c; b = x; break;
  }
  auto byte = [m](double t) { return static_cast<std::uint8_t>(std::lround((t + m) * 255.0)); };
  return {byte(r), byte(g), byte(b)};
}

Status WriteColouredPartsPly(const std::filesystem::path& file,
                             const std::vector<const PointCloud*>& parts, PlyEncoding enc) {
  PointCloud merged;
  std::size_t n = 0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    if (parts[k] == nullptr) return InvalidArgument("{}: part {} is null", file.string(), k);
    n += parts[k]->size();
  }
  merged.xyz.reserve(n);
  merged.rgb.reserve(n);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    merged.xyz.insert(merged.xyz.end(), parts[k]->xyz.begin(), parts[k]->xyz.end());
    merged.rgb.insert(merged.rgb.end(), parts[k]->size(), PartColour(k));
  }
  return WritePointCloudPly(file, merged, enc);
}

Status WriteLabelledPly(const std::filesystem::path& file, const LabelledCloud& cloud,
                        PlyEncoding enc) {
  const std::string name = file.string();
  SGALIGN_RETURN_IF_ERROR(CheckColours(cloud.points).WithContext(name));
  const std::size_t n = cloud.size();
  if (cloud.object_id.size() != n) {
    return InvalidArgument("{}: {} object ids for {} points", name, cloud.object_id.size(), n);
  }
  auto check_length = [&](std::size_t size, std::string_view what) {
    return (size == 0 || size == n)
               ? Status::Ok()
               : InvalidArgument("{}: {} {} labels for {} points", name, size, what, n);
  };
  SGALIGN_RETURN_IF_ERROR(check_length(cloud.global_id.size(), "globalId"));
  SGALIGN_RETURN_IF_ERROR(check_length(cloud.nyu40.size(), "NYU40"));
  SGALIGN_RETURN_IF_ERROR(check_length(cloud.eigen13.size(), "Eigen13"));
  SGALIGN_RETURN_IF_ERROR(check_length(cloud.rio27.size(), "RIO27"));
  auto check_ushort = [&](const std::vector<std::int32_t>& ids, std::string_view what) {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] < 0 || ids[i] > 65535) {
        return InvalidArgument("{}: point {}: {} {} does not fit the PLY's ushort", name, i, what,
                               ids[i]);
      }
    }
    return Status::Ok();
  };
  SGALIGN_RETURN_IF_ERROR(check_ushort(cloud.object_id, "objectId"));
  SGALIGN_RETURN_IF_ERROR(check_ushort(cloud.global_id, "globalId"));

  std::vector<OutColumn> columns;
  AddPointColumns(cloud.points, &columns);
  static const std::int32_t kNoInt = 0;
  auto ints = [](const std::vector<std::int32_t>& v) { return v.empty() ? &kNoInt : v.data(); };
  columns.push_back({"objectId", ScalarType::kUInt16, nullptr, nullptr, ints(cloud.object_id), 1});
  if (!cloud.global_id.empty()) {
    columns.push_back({"globalId", ScalarType::kUInt16, nullptr, nullptr, cloud.global_id.data(), 1});
  }
  if (!cloud.nyu40.empty()) {
    columns.push_back({"NYU40", ScalarType::kUInt8, nullptr, cloud.nyu40.data(), nullptr, 1});
  }
  if (!cloud.eigen13.empty()) {
    columns.push_back({"Eigen13", ScalarType::kUInt8, nullptr, cloud.eigen13.data(), nullptr, 1});
  }
  if (!cloud.rio27.empty()) {
    columns.push_back({"RIO27", ScalarType::kUInt8, nullptr, cloud.rio27.data(), nullptr, 1});
  }
  return WriteFileAtomically(file, EncodePly(columns, n, enc));
}

}  // namespace sgalign

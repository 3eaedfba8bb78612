#include "sgalign/io/npy.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "sgalign/io/file_io.h"
#include "sgalign/io/scalar_type.h"

namespace sgalign {
namespace {

constexpr std::string_view kMagic = "\x93NUMPY";

// ---------------------------------------------------------------------------------------------
// The header: a Python literal (dict, tuples, lists, strings, ints, True/False/None)

struct PyValue {
  enum class Kind { kString, kInt, kBool, kNone, kTuple, kList, kDict };
  Kind kind = Kind::kNone;
  std::string text;             // kString
  std::int64_t number = 0;      // kInt
  bool flag = false;            // kBool
  std::vector<PyValue> items;   // kTuple, kList; kDict: key, value, key, value, ...
};

class PyLiteralParser {
 public:
  explicit PyLiteralParser(std::string_view text) : text_(text) {}

  StatusOr<PyValue> ParseAll() {
    SGALIGN_ASSIGN_OR_RETURN(PyValue v, Parse(0));
    SkipSpace();
    if (pos_ != text_.size()) return Error("unexpected text after the header dict");
    return v;
  }

 private:
  static constexpr int kMaxDepth = 16;

  Status Error(std::string_view what) const {
    return InvalidArgument("bad .npy header at character {}: {}", pos_, what);
  }

  void SkipSpace() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r')) {
      ++pos_;
    }
  }

  bool Consume(char c) {
    SkipSpace();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  bool ConsumeWord(std::string_view word) {
    if (text_.substr(pos_, word.size()) == word) {
      pos_ += word.size();
      return true;
    }
    return false;
  }

  StatusOr<PyValue> Parse(int depth) {
    if (depth > kMaxDepth) return Error("nested too deeply");
    SkipSpace();
    if (pos_ >= text_.size()) return Error("unexpected end");
    const char c = text_[pos_];
    PyValue v;
    if (c == '\'' || c == '"') return ParseString();
    if (c == '(' || c == '[') {
      ++pos_;
      v.kind = c == '(' ? PyValue::Kind::kTuple : PyValue::Kind::kList;
      SGALIGN_RETURN_IF_ERROR(ParseItems(c == '(' ? ')' : ']', depth, false, &v.items));
      return v;
    }
    if (c == '{') {
      ++pos_;
      v.kind = PyValue::Kind::kDict;
      SGALIGN_RETURN_IF_ERROR(ParseItems('}', depth, true, &v.items));
      return v;
    }
    if (ConsumeWord("True")) {
      v.kind = PyValue::Kind::kBool;
      v.flag = true;
      return v;
    }
    if (ConsumeWord("False")) {
      v.kind = PyValue::Kind::kBool;
      return v;
    }
    if (ConsumeWord("None")) return v;
    if (c == '-' || (c >= '0' && c <= '9')) {
      v.kind = PyValue::Kind::kInt;
      const char* begin = text_.data() + pos_;
      const char* end = text_.data() + text_.size();
      auto [ptr, ec] = std::from_chars(begin, end, v.number);
      if (ec != std::errc()) return Error("bad integer");
      pos_ += static_cast<std::size_t>(ptr - begin);
      if (pos_ < text_.size() && text_[pos_] == 'L') ++pos_;  // written by Python 2
      return v;
    }
    return Error(fmt::format("unexpected character '{}'", c));
  }

  StatusOr<PyValue> ParseString() {
    const char quote = text_[pos_++];
    PyValue v;
    v.kind = PyValue::Kind::kString;
    while (true) {
      if (pos_ >= text_.size()) return Error("unterminated string");
      const char c = text_[pos_++];
      if (c == quote) break;
      if (c == '\\') {
        if (pos_ >= text_.size()) return Error("unterminated string");
        v.text.push_back(text_[pos_++]);
        continue;
      }
      v.text.push_back(c);
    }
    return v;
  }

  // Comma-separated items up to `close` (trailing comma allowed); dict items as key: value.
  Status ParseItems(char close, int depth, bool dict, std::vector<PyValue>* items) {
    while (true) {
      if (Consume(close)) return Status::Ok();
      SGALIGN_ASSIGN_OR_RETURN(PyValue item, Parse(depth + 1));
      items->push_back(std::move(item));
      if (dict) {
        if (!Consume(':')) return Error("expected ':' in dict");
        SGALIGN_ASSIGN_OR_RETURN(PyValue value, Parse(depth + 1));
        items->push_back(std::move(value));
      }
      if (Consume(close)) return Status::Ok();
      if (!Consume(',')) return Error(fmt::format("expected ',' or '{}'", close));
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
};

// ---------------------------------------------------------------------------------------------
// dtypes

struct TypeInfo {
  std::string normalised;  // e.g. "<f4", "|u1"
  std::size_t size = 0;
  char kind = 'V';
};

StatusOr<TypeInfo> ParseTypeString(std::string_view s) {
  const std::string original(s);
  char order = '|';
  if (!s.empty() && (s[0] == '<' || s[0] == '>' || s[0] == '|' || s[0] == '=')) {
    order = s[0];
    s.remove_prefix(1);
  }
  if (s.empty()) return InvalidArgument("bad dtype '{}'", original);
  char kind = s[0];
  s.remove_prefix(1);
  if (kind == 'O') return Unimplemented("object dtype '{}' cannot be read (pickled Python objects)", original);
  if (kind == 'a') kind = 'S';
  if (std::string_view("biufcSUVmM").find(kind) == std::string_view::npos) {
    return InvalidArgument("unknown dtype '{}'", original);
  }
  std::string_view unit;
  if (const auto bracket = s.find('['); bracket != std::string_view::npos) {
    if ((kind != 'm' && kind != 'M') || s.back() != ']') return InvalidArgument("bad dtype '{}'", original);
    unit = s.substr(bracket);
    s = s.substr(0, bracket);
  }
  std::size_t count = 0;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, count);
  if (s.empty() || ec != std::errc() || ptr != end || count > (std::size_t{1} << 30)) {
    return InvalidArgument("bad dtype size in '{}'", original);
  }
  const std::size_t size = kind == 'U' ? 4 * count : count;
  const bool has_byte_order = kind != 'S' && kind != 'V' && size > 1;
  if (order == '>' && has_byte_order) {
    return Unimplemented("big-endian dtype '{}' is not supported (save it little-endian)", original);
  }
  TypeInfo info;
  info.kind = kind;
  info.size = size;
  info.normalised = fmt::format("{}{}{}{}", has_byte_order ? '<' : '|', kind, count, unit);
  return info;
}

std::optional<ScalarType> NumericType(std::string_view type) {
  if (type.size() < 3) return std::nullopt;
  const char kind = type[1];
  const std::string_view size = type.substr(2);
  if (kind == 'f') {
    if (size == "4") return ScalarType::kFloat32;
    if (size == "8") return ScalarType::kFloat64;
  } else if (kind == 'i') {
    if (size == "1") return ScalarType::kInt8;
    if (size == "2") return ScalarType::kInt16;
    if (size == "4") return ScalarType::kInt32;
    if (size == "8") return ScalarType::kInt64;
  } else if (kind == 'u' || kind == 'b') {
    if (size == "1") return ScalarType::kUInt8;
    if (kind == 'b') return std::nullopt;
    if (size == "2") return ScalarType::kUInt16;
    if (size == "4") return ScalarType::kUInt32;
    if (size == "8") return ScalarType::kUInt64;
  }
  return std::nullopt;
}

struct Dtype {
  std::string descr;               // simple
  std::vector<NpyField> fields;    // structured
  std::size_t item_size = 0;
};

StatusOr<Dtype> DtypeFromValue(const PyValue& v) {
  Dtype dtype;
  if (v.kind == PyValue::Kind::kString) {
    SGALIGN_ASSIGN_OR_RETURN(TypeInfo info, ParseTypeString(v.text));
    dtype.descr = info.normalised;
    dtype.item_size = info.size;
    return dtype;
  }
  if (v.kind != PyValue::Kind::kList) {
    return InvalidArgument("'descr' must be a type string or a list of (name, type) fields");
  }
  std::set<std::string> names;
  for (const PyValue& f : v.items) {
    if (f.kind != PyValue::Kind::kTuple || f.items.size() < 2) {
      return InvalidArgument("structured dtype: each field must be a (name, type) tuple");
    }
    if (f.items[0].kind != PyValue::Kind::kString) {
      return Unimplemented("structured dtype: field titles (name tuples) are not supported");
    }
    const std::string& name = f.items[0].text;
    if (f.items[1].kind == PyValue::Kind::kList) {
      return Unimplemented("structured dtype: nested field '{}' is not supported", name);
    }
    if (f.items[1].kind != PyValue::Kind::kString) {
      return InvalidArgument("structured dtype: field '{}' has no type string", name);
    }
    if (f.items.size() > 2) {
      return Unimplemented("structured dtype: sub-array field '{}' is not supported", name);
    }
    if (!name.empty() && !names.insert(name).second) {
      return InvalidArgument("structured dtype: field '{}' appears twice", name);
    }
    auto info = ParseTypeString(f.items[1].text);
    if (!info.ok()) return info.status().WithContext(fmt::format("field '{}'", name));
    dtype.fields.push_back({name, info->normalised, dtype.item_size, info->size});
    dtype.item_size += info->size;
  }
  return dtype;
}

std::string DescrLiteral(const Dtype& dtype) {
  if (dtype.fields.empty() && !dtype.descr.empty()) return fmt::format("'{}'", dtype.descr);
  std::string out = "[";
  for (std::size_t i = 0; i < dtype.fields.size(); ++i) {
    if (i > 0) out += ", ";
    fmt::format_to(std::back_inserter(out), "('{}', '{}')", dtype.fields[i].name,
                   dtype.fields[i].type);
  }
  return out + "]";
}

StatusOr<std::size_t> CountItems(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (std::size_t d : shape) {
    if (__builtin_mul_overflow(n, d, &n)) return ResourceExhausted("shape overflows");
  }
  return n;
}

std::string ShapeLiteral(const std::vector<std::size_t>& shape) {
  if (shape.size() == 1) return fmt::format("({},)", shape[0]);
  return fmt::format("({})", fmt::join(shape, ", "));
}

std::uint32_t LoadLittle(const std::uint8_t* p, std::size_t bytes) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < bytes; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

// ---------------------------------------------------------------------------------------------
// data.npy fields

// A numeric field of a structured array.
struct FieldReader {
  const NpyField* field = nullptr;
  ScalarType type = ScalarType::kUInt8;
  // Calls fn(i, value) for every item of the 1-d array, in order.
  template <typename Fn>
  void ForEach(const NpyArray& a, Fn&& fn) const {
    ForEachScalar(a.data.data() + field->offset, a.item_size, a.num_items(), type, false, fn);
  }
};

const NpyField* FindFieldLoose(const NpyArray& a, std::string_view name) {
  if (const NpyField* f = a.FindField(name)) return f;
  for (const NpyField& f : a.fields) {
    if (f.name.size() == name.size() &&
        std::equal(f.name.begin(), f.name.end(), name.begin(), [](char x, char y) {
          return std::tolower(static_cast<unsigned char>(x)) ==
                 std::tolower(static_cast<unsigned char>(y));
        })) {
      return &f;
    }
  }
  return nullptr;
}

// nullopt when absent; an error when present with an unusable type.
StatusOr<std::optional<FieldReader>> FindNumericField(const NpyArray& a, std::string_view name,
                                                      bool want_float) {
  const NpyField* f = FindFieldLoose(a, name);
  if (f == nullptr) return std::optional<FieldReader>();
  const auto type = NumericType(f->type);
  const bool ok = type && (want_float ? IsFloatType(*type) : !IsFloatType(*type));
  if (!ok) {
    return InvalidArgument("field '{}' has type '{}', expected {}", f->name, f->type,
                           want_float ? "a float type" : "an integer type");
  }
  return std::optional<FieldReader>(FieldReader{f, *type});
}

}  // namespace

std::size_t NpyArray::num_items() const {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  return n;
}

const NpyField* NpyArray::FindField(std::string_view name) const {
  for (const NpyField& f : fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

StatusOr<NpyArray> ParseNpy(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0) {
    return InvalidArgument("not a .npy file (bad magic)");
  }
  const int major = bytes[6];
  if (major < 1 || major > 3) {
    return Unimplemented(".npy format version {}.{} is not supported (1.0 to 3.0 are)", major,
                         bytes[7]);
  }
  const std::size_t len_bytes = major == 1 ? 2 : 4;
  const std::size_t prefix = 8 + len_bytes;
  if (bytes.size() < prefix) return DataLoss("truncated .npy header");
  const std::size_t header_len = LoadLittle(bytes.data() + 8, len_bytes);
  if (header_len > bytes.size() - prefix) {
    return DataLoss("truncated .npy header: {} bytes announced, {} present", header_len,
                    bytes.size() - prefix);
  }
  const std::string_view text(reinterpret_cast<const char*>(bytes.data() + prefix), header_len);
  SGALIGN_ASSIGN_OR_RETURN(PyValue dict, PyLiteralParser(text).ParseAll());
  if (dict.kind != PyValue::Kind::kDict) return InvalidArgument("the .npy header is not a dict");

  const PyValue* descr = nullptr;
  const PyValue* fortran = nullptr;
  const PyValue* shape = nullptr;
  for (std::size_t i = 0; i + 1 < dict.items.size(); i += 2) {
    const PyValue& key = dict.items[i];
    const std::string k = key.kind == PyValue::Kind::kString ? key.text : "";
    const PyValue* value = &dict.items[i + 1];
    if (k == "descr") {
      descr = value;
    } else if (k == "fortran_order") {
      fortran = value;
    } else if (k == "shape") {
      shape = value;
    } else {
      return InvalidArgument("unexpected key '{}' in the .npy header", k);
    }
  }
  if (descr == nullptr || fortran == nullptr || shape == nullptr) {
    return InvalidArgument("the .npy header lacks one of 'descr', 'fortran_order', 'shape'");
  }
  if (fortran->kind != PyValue::Kind::kBool) {
    return InvalidArgument("'fortran_order' must be True or False");
  }
  if (shape->kind != PyValue::Kind::kTuple) return InvalidArgument("'shape' must be a tuple");

  NpyArray array;
  for (const PyValue& d : shape->items) {
    if (d.kind != PyValue::Kind::kInt || d.number < 0) {
      return InvalidArgument("'shape' must hold non-negative integers");
    }
    array.shape.push_back(static_cast<std::size_t>(d.number));
  }
  if (fortran->flag && array.shape.size() > 1) {
    return Unimplemented("fortran-order (column-major) arrays are not supported; save with C order");
  }
  SGALIGN_ASSIGN_OR_RETURN(Dtype dtype, DtypeFromValue(*descr));
  array.descr = dtype.descr;
  array.fields = std::move(dtype.fields);
  array.item_size = dtype.item_size;

  SGALIGN_ASSIGN_OR_RETURN(std::size_t items, CountItems(array.shape));
  std::size_t expected = 0;
  if (__builtin_mul_overflow(items, array.item_size, &expected)) {
    return ResourceExhausted("array of {} items of {} bytes is too large", items, array.item_size);
  }
  const std::size_t present = bytes.size() - prefix - header_len;
  if (present < expected) {
    return DataLoss("truncated data: expected {} bytes for shape {}, found {}", expected,
                    ShapeLiteral(array.shape), present);
  }
  if (present > expected) {
    return InvalidArgument("{} bytes after the array data (shape {} needs {})", present - expected,
                           ShapeLiteral(array.shape), expected);
  }
  const std::uint8_t* data = bytes.data() + prefix + header_len;
  array.data.assign(data, data + expected);
  return array;
}

StatusOr<NpyArray> ReadNpy(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(std::string bytes, ReadFileBytes(file));
  auto array = ParseNpy(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  if (!array.ok()) return array.status().WithContext(file.string());
  return array;
}

Status WriteNpy(const std::filesystem::path& file, std::string_view descr,
                const std::vector<std::size_t>& shape, std::span<const std::uint8_t> data) {
  const std::string name = file.string();
  PyValue value;
  if (!descr.empty() && descr.front() == '[') {
    auto parsed = PyLiteralParser(descr).ParseAll();
    if (!parsed.ok()) return parsed.status().WithContext(name + ": descr");
    value = std::move(*parsed);
  } else {
    value.kind = PyValue::Kind::kString;
    value.text = std::string(descr);
  }
  auto dtype = DtypeFromValue(value);
  if (!dtype.ok()) return dtype.status().WithContext(name);
  auto items = CountItems(shape);
  if (!items.ok()) return items.status().WithContext(name);
  std::size_t expected = 0;
  if (__builtin_mul_overflow(*items, dtype->item_size, &expected) || data.size() != expected) {
    return InvalidArgument("{}: {} data bytes for shape {} of {}-byte items", name, data.size(),
                           ShapeLiteral(shape), dtype->item_size);
  }
  std::string header = fmt::format("{{'descr': {}, 'fortran_order': False, 'shape': {}, }}",
                                   DescrLiteral(*dtype), ShapeLiteral(shape));
  // Pad with spaces and a final newline so that the data starts on a 64-byte boundary; format
  // 2.0 only when the padded header does not fit 1.0's 16-bit length.
  auto padded_total = [&header](std::size_t prefix) {
    return (prefix + header.size() + 1 + 63) / 64 * 64;
  };
  const bool v2 = padded_total(10) - 10 > 65535;
  const std::size_t prefix = v2 ? 12 : 10;
  const std::size_t total = padded_total(prefix);
  header.append(total - prefix - header.size() - 1, ' ');
  header.push_back('\n');
  std::string out(kMagic);
  out.push_back(static_cast<char>(v2 ? 2 : 1));
  out.push_back(0);
  const auto len = static_cast<std::uint32_t>(header.size());
  for (std::size_t i = 0; i < (v2 ? 4U : 2U); ++i) out.push_back(static_cast<char>((len >> (8 * i)) & 0xFF));
  out += header;
  out.append(reinterpret_cast<const char*>(data.data()), data.size());
  return WriteFileAtomically(file, out);
}

Status WriteNpyFloat32(const std::filesystem::path& file, const std::vector<std::size_t>& shape,
                       std::span<const float> values) {
  return WriteNpy(file, "<f4", shape,
                  std::span(reinterpret_cast<const std::uint8_t*>(values.data()), values.size_bytes()));
}

Status WriteNpyInt32(const std::filesystem::path& file, const std::vector<std::size_t>& shape,
                     std::span<const std::int32_t> values) {
  return WriteNpy(file, "<i4", shape,
                  std::span(reinterpret_cast<const std::uint8_t*>(values.data()), values.size_bytes()));
}

StatusOr<LabelledCloud> SubscanFromNpy(const NpyArray& a) {
  if (a.fields.empty()) {
    return InvalidArgument("not a sub-scan dump: dtype '{}' is not structured", a.descr);
  }
  if (a.shape.size() != 1) {
    return InvalidArgument("not a sub-scan dump: shape {} is not one-dimensional",
                           ShapeLiteral(a.shape));
  }
  std::array<std::optional<FieldReader>, 3> xyz;
  constexpr std::array<std::string_view, 3> kAxes = {"x", "y", "z"};
  for (std::size_t k = 0; k < 3; ++k) {
    SGALIGN_ASSIGN_OR_RETURN(auto f, FindNumericField(a, kAxes[k], true));
    if (!f) return InvalidArgument("not a sub-scan dump: no field '{}'", kAxes[k]);
    xyz[k] = *f;
  }
  auto int_field = [&](std::string_view field) { return FindNumericField(a, field, false); };
  SGALIGN_ASSIGN_OR_RETURN(auto object_id, int_field("objectId"));
  if (!object_id) return InvalidArgument("not a sub-scan dump: no field 'objectId'");
  SGALIGN_ASSIGN_OR_RETURN(auto red, int_field("red"));
  SGALIGN_ASSIGN_OR_RETURN(auto green, int_field("green"));
  SGALIGN_ASSIGN_OR_RETURN(auto blue, int_field("blue"));
  SGALIGN_ASSIGN_OR_RETURN(auto global_id, int_field("globalId"));
  SGALIGN_ASSIGN_OR_RETURN(auto nyu40, int_field("NYU40"));
  SGALIGN_ASSIGN_OR_RETURN(auto eigen13, int_field("Eigen13"));
  SGALIGN_ASSIGN_OR_RETURN(auto rio27, int_field("RIO27"));

  const std::size_t n = a.shape[0];
  LabelledCloud cloud;
  cloud.points.xyz.resize(n);
  for (int k = 0; k < 3; ++k) {
    xyz[static_cast<std::size_t>(k)]->ForEach(a, [&](std::size_t i, double v) {
      cloud.points.xyz[i][k] = static_cast<float>(v);
    });
  }
  if (red && green && blue) {
    cloud.points.rgb.resize(n);
    const std::array<const FieldReader*, 3> channels = {&*red, &*green, &*blue};
    for (std::size_t k = 0; k < 3; ++k) {
      channels[k]->ForEach(a, [&](std::size_t i, double v) {
        cloud.points.rgb[i][k] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
      });
    }
  }
  // Stores a label column; the first value that fails `valid` is reported.
  auto labels = [&](const FieldReader& f, auto* out, auto valid, std::string_view what) -> Status {
    out->resize(n);
    std::size_t bad = n;
    double bad_value = 0;
    f.ForEach(a, [&](std::size_t i, double v) {
      if (!valid(v)) {
        if (bad == n) {
          bad = i;
          bad_value = v;
        }
        return;
      }
      (*out)[i] = static_cast<typename std::decay_t<decltype(*out)>::value_type>(v);
    });
    if (bad == n) return Status::Ok();
    return InvalidArgument("item {}: {} {} is not {}", bad, f.field->name, bad_value, what);
  };
  auto ids = [&](const FieldReader& f, std::vector<std::int32_t>* out) {
    return labels(f, out, [](double v) {
      return v >= std::numeric_limits<std::int32_t>::min() &&
             v <= std::numeric_limits<std::int32_t>::max();
    }, "a 32-bit integer");
  };
  auto classes = [&](const FieldReader& f, std::vector<std::uint8_t>* out) {
    return labels(f, out, [](double v) { return v >= 0 && v <= 255; }, "in 0..255");
  };
  SGALIGN_RETURN_IF_ERROR(ids(*object_id, &cloud.object_id));
  if (global_id) SGALIGN_RETURN_IF_ERROR(ids(*global_id, &cloud.global_id));
  if (nyu40) SGALIGN_RETURN_IF_ERROR(classes(*nyu40, &cloud.nyu40));
  if (eigen13) SGALIGN_RETURN_IF_ERROR(classes(*eigen13, &cloud.eigen13));
  if (rio27) SGALIGN_RETURN_IF_ERROR(classes(*rio27, &cloud.rio27));
  return cloud;
}

StatusOr<LabelledCloud> ReadSubscanNpy(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(NpyArray array, ReadNpy(file));
  auto cloud = SubscanFromNpy(array);
  if (!cloud.ok()) return cloud.status().WithContext(file.string());
  return cloud;
}

Status WriteSubscanNpy(const std::filesystem::path& file, const LabelledCloud& cloud) {
  const std::string name = file.string();
  const std::size_t n = cloud.size();
  if (cloud.points.has_color() && cloud.points.rgb.size() != n) {
    return InvalidArgument("{}: {} colours for {} points", name, cloud.points.rgb.size(), n);
  }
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
  auto check_int16 = [&](const std::vector<std::int32_t>& ids, std::string_view what) {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] < std::numeric_limits<std::int16_t>::min() ||
          ids[i] > std::numeric_limits<std::int16_t>::max()) {
        return InvalidArgument("{}: point {}: {} {} does not fit data.npy's int16", name, i, what,
                               ids[i]);
      }
    }
    return Status::Ok();
  };
  SGALIGN_RETURN_IF_ERROR(check_int16(cloud.object_id, "objectId"));
  SGALIGN_RETURN_IF_ERROR(check_int16(cloud.global_id, "globalId"));

  constexpr std::size_t kItem = 3 * 4 + 3 + 2 * 2 + 3;
  std::vector<std::uint8_t> data(n * kItem);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* p = data.data() + i * kItem;
    std::memcpy(p, cloud.points.xyz[i].data(), 12);
    if (cloud.points.has_color()) std::memcpy(p + 12, cloud.points.rgb[i].data(), 3);
    const auto object_id = static_cast<std::int16_t>(cloud.object_id[i]);
    const auto global_id =
        static_cast<std::int16_t>(cloud.global_id.empty() ? 0 : cloud.global_id[i]);
    std::memcpy(p + 15, &object_id, 2);
    std::memcpy(p + 17, &global_id, 2);
    p[19] = cloud.nyu40.empty() ? 0 : cloud.nyu40[i];
    p[20] = cloud.eigen13.empty() ? 0 : cloud.eigen13[i];
    p[21] = cloud.rio27.empty() ? 0 : cloud.rio27[i];
  }
  return WriteNpy(file,
                  "[('x', '<f4'), ('y', '<f4'), ('z', '<f4'), ('red', '|u1'), ('green', '|u1'), "
                  "('blue', '|u1'), ('objectId', '<i2'), ('globalId', '<i2'), ('NYU40', '|u1'), "
                  "('Eigen13', '|u1'), ('RIO27', '|u1')]",
                  {n}, data);
}

}  // namespace sgalign

#include "sgalign/io/npy.h"

#include <cstring>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::ExpectCloudsEqual;
using ::sgalign::testing::ReadRaw;
using ::sgalign::testing::TempDir;
using ::sgalign::testing::TestData;
using ::sgalign::testing::WriteRaw;
using ::testing::HasSubstr;

constexpr std::string_view kFixture = "rscan/7f30f368-42f9-27ed-852b-e6cfc067acea/data.npy";

// A .npy file made by hand: magic, version, header length, the header dict text, then data.
std::string NpyBytes(std::string_view dict, std::string_view data, int major = 1) {
  std::string header(dict);
  header.push_back('\n');
  std::string out = "\x93NUMPY";
  out.push_back(static_cast<char>(major));
  out.push_back(0);
  const auto len = static_cast<std::uint32_t>(header.size());
  const int len_bytes = major == 1 ? 2 : 4;
  for (int i = 0; i < len_bytes; ++i) out.push_back(static_cast<char>((len >> (8 * i)) & 0xFF));
  return out + header + std::string(data);
}

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

template <typename T>
void Append(std::string* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out->append(bytes, sizeof(T));
}

LabelledCloud SampleLabelled() {
  LabelledCloud c;
  for (int i = 0; i < 40; ++i) {
    c.points.xyz.emplace_back(0.5F * static_cast<float>(i), -0.25F, 1.0F / static_cast<float>(i + 1));
    c.points.rgb.push_back({static_cast<std::uint8_t>(i), 100, 200});
    c.object_id.push_back(i % 5 == 0 ? -2 : i % 5);
    c.global_id.push_back(300 + i % 5);
    c.nyu40.push_back(static_cast<std::uint8_t>(i));
    c.eigen13.push_back(static_cast<std::uint8_t>(i % 13));
    c.rio27.push_back(static_cast<std::uint8_t>(255 - i));
  }
  return c;
}

TEST(Npy, Float32ArrayRoundTripsWithShape) {
  TempDir dir;
  const std::vector<float> values = {1.5F, -2.0F, 3.25F, 0.0F, 1e-30F, 7.0F};
  ASSERT_TRUE(WriteNpyFloat32(dir / "a.npy", {2, 3}, values).ok());
  auto array = ReadNpy(dir / "a.npy");
  ASSERT_TRUE(array.ok()) << array.status().ToString();
  EXPECT_EQ(array->descr, "<f4");
  EXPECT_TRUE(array->fields.empty());
  EXPECT_EQ(array->shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(array->item_size, 4U);
  ASSERT_EQ(array->data.size(), 24U);
  std::vector<float> back(6);
  std::memcpy(back.data(), array->data.data(), 24);
  EXPECT_EQ(back, values);
}

TEST(Npy, Int32ArrayRoundTripsIncludingZeroDimensions) {
  TempDir dir;
  const std::vector<std::int32_t> values = {-7, 0, 2147483647};
  ASSERT_TRUE(WriteNpyInt32(dir / "i.npy", {3}, values).ok());
  auto array = ReadNpy(dir / "i.npy");
  ASSERT_TRUE(array.ok()) << array.status().ToString();
  EXPECT_EQ(array->descr, "<i4");
  EXPECT_EQ(array->shape, (std::vector<std::size_t>{3}));
  std::int32_t last = 0;
  std::memcpy(&last, array->data.data() + 8, 4);
  EXPECT_EQ(last, 2147483647);

  ASSERT_TRUE(WriteNpyInt32(dir / "e.npy", {0, 4}, {}).ok());
  auto empty = ReadNpy(dir / "e.npy");
  ASSERT_TRUE(empty.ok()) << empty.status().ToString();
  EXPECT_EQ(empty->num_items(), 0U);
}

TEST(Npy, HeaderIsPaddedSoThatDataStartsOn64Bytes) {
  TempDir dir;
  ASSERT_TRUE(WriteNpyFloat32(dir / "a.npy", {1}, std::vector<float>{1.0F}).ok());
  const std::string bytes = ReadRaw(dir / "a.npy");
  const std::size_t header_len = static_cast<unsigned char>(bytes[8]) |
                                 (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0U);
  EXPECT_EQ(bytes[10 + header_len - 1], '\n');
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }";
  EXPECT_EQ(bytes.substr(10, dict.size()), dict);
}

TEST(Npy, WriterRejectsDataThatDoesNotMatchTheShape) {
  TempDir dir;
  Status s = WriteNpyFloat32(dir / "a.npy", {2, 2}, std::vector<float>{1, 2, 3});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir / "a.npy"));
}

TEST(SubscanNpy, ReadsTheNumpyWrittenFixture) {
  auto cloud = ReadSubscanNpy(TestData(kFixture));
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  ASSERT_EQ(cloud->size(), 5U);
  EXPECT_EQ(cloud->points.xyz[2], Eigen::Vector3f(3.0F, 0.0F, 2.5F));
  EXPECT_EQ(cloud->points.rgb[3], (Rgb{140, 86, 75}));
  EXPECT_EQ(cloud->object_id, (std::vector<std::int32_t>{1, 1, 1, 2, 2}));
  EXPECT_EQ(cloud->global_id[0], 146);
  EXPECT_EQ(cloud->nyu40[4], 6);
  EXPECT_EQ(cloud->eigen13[0], 12);
  EXPECT_EQ(cloud->rio27[3], 11);
}

TEST(SubscanNpy, RoundTripKeepsEveryFieldAndWritesTheReferenceDtype) {
  TempDir dir;
  const LabelledCloud cloud = SampleLabelled();
  ASSERT_TRUE(WriteSubscanNpy(dir / "data.npy", cloud).ok());
  auto read = ReadSubscanNpy(dir / "data.npy");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectCloudsEqual(cloud.points, read->points);
  EXPECT_EQ(read->object_id, cloud.object_id);
  EXPECT_EQ(read->global_id, cloud.global_id);
  EXPECT_EQ(read->nyu40, cloud.nyu40);
  EXPECT_EQ(read->eigen13, cloud.eigen13);
  EXPECT_EQ(read->rio27, cloud.rio27);

  auto array = ReadNpy(dir / "data.npy");
  ASSERT_TRUE(array.ok());
  EXPECT_EQ(array->item_size, 22U);
  EXPECT_EQ(array->shape, (std::vector<std::size_t>{40}));
  std::vector<std::string> layout;
  for (const NpyField& f : array->fields) layout.push_back(f.name + " " + f.type);
  EXPECT_EQ(layout, (std::vector<std::string>{"x <f4", "y <f4", "z <f4", "red |u1", "green |u1",
                                              "blue |u1", "objectId <i2", "globalId <i2",
                                              "NYU40 |u1", "Eigen13 |u1", "RIO27 |u1"}));
  EXPECT_EQ(array->FindField("objectId")->offset, 15U);
}

TEST(SubscanNpy, WriterRejectsIdsOutsideInt16) {
  TempDir dir;
  LabelledCloud cloud = SampleLabelled();
  cloud.global_id[1] = 40000;
  Status s = WriteSubscanNpy(dir / "data.npy", cloud);
  EXPECT_THAT(s.message(), HasSubstr("point 1: globalId 40000 does not fit data.npy's int16"));
}

TEST(SubscanNpy, ReadsHandBuiltBytesWithAnyFieldOrderExtraFieldsAndVersion2) {
  TempDir dir;
  std::string data;
  for (int i = 0; i < 3; ++i) {
    Append<std::int32_t>(&data, 10 + i);      // objectId
    Append<double>(&data, 0.5 * i);           // z
    Append<float>(&data, -1.0F);              // y
    data += "pad";                            // unnamed padding
    Append<float>(&data, static_cast<float>(i));  // x
    Append<std::uint8_t>(&data, 7);           // nyu40 (lower case)
  }
  WriteRaw(dir / "data.npy",
           NpyBytes("{'descr': [('objectId', '=i4'), ('z', '<f8'), ('y', '<f4'), ('', '|V3'), "
                    "('x', '<f4'), ('nyu40', '|u1')], 'fortran_order': False, 'shape': (3L,), }",
                    data, 2));
  auto cloud = ReadSubscanNpy(dir / "data.npy");
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  ASSERT_EQ(cloud->size(), 3U);
  EXPECT_EQ(cloud->points.xyz[2], Eigen::Vector3f(2.0F, -1.0F, 1.0F));
  EXPECT_EQ(cloud->object_id, (std::vector<std::int32_t>{10, 11, 12}));
  EXPECT_EQ(cloud->nyu40, (std::vector<std::uint8_t>{7, 7, 7}));
  EXPECT_FALSE(cloud->points.has_color());
  EXPECT_TRUE(cloud->global_id.empty());
}

TEST(SubscanNpy, RequiresCoordinatesAndObjectIds) {
  TempDir dir;
  std::string data;
  Append<float>(&data, 1.0F);
  Append<float>(&data, 2.0F);
  Append<float>(&data, 3.0F);
  WriteRaw(dir / "data.npy", NpyBytes("{'descr': [('x', '<f4'), ('y', '<f4'), ('z', '<f4')], "
                                      "'fortran_order': False, 'shape': (1,)}", data));
  EXPECT_THAT(ReadSubscanNpy(dir / "data.npy").status().message(), HasSubstr("no field 'objectId'"));

  ASSERT_TRUE(WriteNpyFloat32(dir / "plain.npy", {1, 3}, std::vector<float>{1, 2, 3}).ok());
  EXPECT_THAT(ReadSubscanNpy(dir / "plain.npy").status().message(), HasSubstr("not structured"));
}

struct BadNpy {
  std::string name;
  std::string bytes;
  StatusCode code;
  std::string message;
};

std::vector<BadNpy> BadNpyCases() {
  const std::string f4x4(16, '\0');
  return {
      {"BadMagic", "\x93NUMPZ\x01\x00\x10\x00{}", StatusCode::kInvalidArgument, "bad magic"},
      {"TooShort", "\x93NUM", StatusCode::kInvalidArgument, "bad magic"},
      {"UnknownVersion", NpyBytes("{}", "", 9), StatusCode::kUnimplemented, "version 9.0"},
      {"FortranOrder",
       NpyBytes("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2), }", f4x4),
       StatusCode::kUnimplemented, "fortran-order"},
      {"BigEndian", NpyBytes("{'descr': '>f4', 'fortran_order': False, 'shape': (4,), }", f4x4),
       StatusCode::kUnimplemented, "big-endian dtype '>f4'"},
      {"BigEndianField",
       NpyBytes("{'descr': [('x', '>i2')], 'fortran_order': False, 'shape': (8,), }", f4x4),
       StatusCode::kUnimplemented, "field 'x': big-endian"},
      {"ObjectDtype", NpyBytes("{'descr': '|O', 'fortran_order': False, 'shape': (2,), }", f4x4),
       StatusCode::kUnimplemented, "object dtype"},
      {"TruncatedData", NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (5,), }", f4x4),
       StatusCode::kDataLoss, "truncated data: expected 20 bytes for shape (5,), found 16"},
      {"TrailingBytes", NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }", f4x4),
       StatusCode::kInvalidArgument, "4 bytes after the array data"},
      {"HeaderLongerThanFile", std::string("\x93NUMPY\x01\x00\xFF\x7F{'descr'", 18),
       StatusCode::kDataLoss, "truncated .npy header"},
      {"MissingShape", NpyBytes("{'descr': '<f4', 'fortran_order': False}", f4x4),
       StatusCode::kInvalidArgument, "lacks one of"},
      {"NegativeShape", NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (-4,)}", f4x4),
       StatusCode::kInvalidArgument, "non-negative"},
      {"ShapeOverflow",
       NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (4294967296, 4294967296, 16)}", f4x4),
       StatusCode::kResourceExhausted, "overflows"},
      {"NestedField",
       NpyBytes("{'descr': [('p', [('x', '<f4')])], 'fortran_order': False, 'shape': (4,)}", f4x4),
       StatusCode::kUnimplemented, "nested field 'p'"},
      {"SubArrayField",
       NpyBytes("{'descr': [('p', '<f4', (4,))], 'fortran_order': False, 'shape': (1,)}", f4x4),
       StatusCode::kUnimplemented, "sub-array field 'p'"},
      {"UnknownKey", NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), 'x': 1}", f4x4),
       StatusCode::kInvalidArgument, "unexpected key 'x'"},
      {"UnterminatedString", NpyBytes("{'descr': '<f4, 'shape': (4,)}", f4x4),
       StatusCode::kInvalidArgument, "bad .npy header"},
      {"DeepNesting", NpyBytes(std::string(500, '(') + std::string(500, ')'), ""),
       StatusCode::kInvalidArgument, "nested too deeply"},
  };
}

class NpyRejects : public ::testing::TestWithParam<BadNpy> {};

TEST_P(NpyRejects, WithAClearError) {
  const BadNpy& c = GetParam();
  auto array = ParseNpy(Bytes(c.bytes));
  EXPECT_EQ(array.status().code(), c.code) << array.status().ToString();
  EXPECT_THAT(array.status().message(), HasSubstr(c.message));
}

INSTANTIATE_TEST_SUITE_P(Malformed, NpyRejects, ::testing::ValuesIn(BadNpyCases()),
                         [](const auto& param_info) { return param_info.param.name; });

TEST(Npy, FileErrorsNameTheFile) {
  TempDir dir;
  WriteRaw(dir / "bad.npy", "not numpy at all");
  auto array = ReadNpy(dir / "bad.npy");
  EXPECT_THAT(array.status().message(), HasSubstr("bad.npy: not a .npy file"));
  EXPECT_EQ(ReadNpy(dir / "missing.npy").status().code(), StatusCode::kNotFound);
}

TEST(Npy, EveryTruncationOfAValidFileIsAnErrorNotACrash) {
  TempDir dir;
  ASSERT_TRUE(WriteSubscanNpy(dir / "data.npy", SampleLabelled()).ok());
  const std::string bytes = ReadRaw(dir / "data.npy");
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::string prefix = bytes.substr(0, n);
    EXPECT_FALSE(ParseNpy(Bytes(prefix)).ok()) << "prefix of " << n << " bytes";
  }
  EXPECT_TRUE(ParseNpy(Bytes(bytes)).ok());
}

TEST(Npy, CorruptedHeadersNeverCrash) {
  TempDir dir;
  ASSERT_TRUE(WriteSubscanNpy(dir / "data.npy", SampleLabelled()).ok());
  const std::string bytes = ReadRaw(dir / "data.npy");
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> where(0, 200);
  std::uniform_int_distribution<int> value(0, 255);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string copy = bytes;
    for (int k = 0; k < 3; ++k) copy[where(rng)] = static_cast<char>(value(rng));
    auto array = ParseNpy(Bytes(copy));
    if (array.ok()) {
      EXPECT_EQ(array->data.size(), array->item_size * array->num_items());
    }
  }
}

}  // namespace
}  // namespace sgalign

#include "sgalign/io/ply.h"

#include <bit>
#include <cstring>
#include <random>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::ExpectCloudsEqual;
using ::sgalign::testing::TempDir;
using ::sgalign::testing::TestData;
using ::sgalign::testing::WriteRaw;
using ::testing::HasSubstr;

constexpr std::string_view kFixture =
    "rscan/7f30f36c-42f9-27ed-87c6-23ceb65f1f9b/labels.instances.align.annotated.v2.ply";

PointCloud SampleCloud(bool colour) {
  PointCloud c;
  for (int i = 0; i < 50; ++i) {
    c.xyz.emplace_back(0.013F * static_cast<float>(i), -1.5F + static_cast<float>(i) / 7.0F,
                       1.0e-6F * static_cast<float>(i));
    if (colour) c.rgb.push_back({static_cast<std::uint8_t>(i * 5), 7, static_cast<std::uint8_t>(255 - i)});
  }
  return c;
}

LabelledCloud SampleLabelled() {
  LabelledCloud c;
  c.points = SampleCloud(true);
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.object_id.push_back(static_cast<std::int32_t>(i % 4));
    c.global_id.push_back(static_cast<std::int32_t>(1000 + i % 4));
    c.nyu40.push_back(static_cast<std::uint8_t>(i % 40));
    c.eigen13.push_back(static_cast<std::uint8_t>(i % 13));
    c.rio27.push_back(static_cast<std::uint8_t>(i % 27));
  }
  return c;
}

void ExpectLabelledEqual(const LabelledCloud& e, const LabelledCloud& a) {
  ExpectCloudsEqual(e.points, a.points);
  EXPECT_EQ(e.object_id, a.object_id);
  EXPECT_EQ(e.global_id, a.global_id);
  EXPECT_EQ(e.nyu40, a.nyu40);
  EXPECT_EQ(e.eigen13, a.eigen13);
  EXPECT_EQ(e.rio27, a.rio27);
}

template <typename T>
void Append(std::string* out, T value, bool big_endian = false) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (big_endian) std::reverse(bytes, bytes + sizeof(T));
  out->append(bytes, sizeof(T));
}

std::string BodyOf(const std::filesystem::path& file) {
  const std::string bytes = testing::ReadRaw(file);
  return bytes.substr(bytes.find("end_header\n") + 11);
}

class PlyRoundTrip : public ::testing::TestWithParam<PlyEncoding> {};

TEST_P(PlyRoundTrip, PlainCloudWithColourReadsBackExactly) {
  TempDir dir;
  const PointCloud cloud = SampleCloud(true);
  ASSERT_TRUE(WritePointCloudPly(dir / "c.ply", cloud, GetParam()).ok());
  auto read = ReadPointCloudPly(dir / "c.ply");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectCloudsEqual(cloud, *read);
}

TEST_P(PlyRoundTrip, PlainCloudWithoutColourHasNoColour) {
  TempDir dir;
  const PointCloud cloud = SampleCloud(false);
  ASSERT_TRUE(WritePointCloudPly(dir / "c.ply", cloud, GetParam()).ok());
  auto read = ReadPointCloudPly(dir / "c.ply");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_FALSE(read->has_color());
  ExpectCloudsEqual(cloud, *read);
}

TEST_P(PlyRoundTrip, LabelledCloudReadsBackExactly) {
  TempDir dir;
  const LabelledCloud cloud = SampleLabelled();
  ASSERT_TRUE(WriteLabelledPly(dir / "l.ply", cloud, GetParam()).ok());
  auto read = ReadLabelledPly(dir / "l.ply");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectLabelledEqual(cloud, *read);
}

TEST_P(PlyRoundTrip, EmptyCloudRoundTrips) {
  TempDir dir;
  ASSERT_TRUE(WritePointCloudPly(dir / "e.ply", PointCloud{}, GetParam()).ok());
  auto read = ReadPointCloudPly(dir / "e.ply");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_TRUE(read->empty());
}

INSTANTIATE_TEST_SUITE_P(Encodings, PlyRoundTrip,
                         ::testing::Values(PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii),
                         [](const auto& param_info) {
                           return param_info.param == PlyEncoding::kAscii ? "Ascii" : "BinaryLittleEndian";
                         });

TEST(LabelledPly, WritesThe3RScanVertexLayoutInOrder) {
  TempDir dir;
  ASSERT_TRUE(WriteLabelledPly(dir / "l.ply", SampleLabelled()).ok());
  const std::string bytes = testing::ReadRaw(dir / "l.ply");
  EXPECT_THAT(bytes, HasSubstr("format binary_little_endian 1.0\n"));
  EXPECT_THAT(bytes, HasSubstr("element vertex 50\n"
                               "property float x\nproperty float y\nproperty float z\n"
                               "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                               "property ushort objectId\nproperty ushort globalId\n"
                               "property uchar NYU40\nproperty uchar Eigen13\nproperty uchar RIO27\n"
                               "end_header\n"));
  EXPECT_EQ(BodyOf(dir / "l.ply").size(), 50U * (12 + 3 + 4 + 3));
}

TEST(LabelledPly, ReadsTheHandWrittenAsciiFixtureWithFaces) {
  auto cloud = ReadLabelledPly(TestData(kFixture));
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  ASSERT_EQ(cloud->size(), 12U);
  EXPECT_EQ(cloud->points.xyz[4], Eigen::Vector3f(0.5F, 0.5F, 0.45F));
  EXPECT_EQ(cloud->points.rgb[4], (Rgb{188, 189, 34}));
  EXPECT_EQ(cloud->object_id,
            (std::vector<std::int32_t>{1, 1, 1, 1, 2, 2, 2, 3, 3, 3, 0, 9}));
  EXPECT_EQ(cloud->global_id[7], 7);
  EXPECT_EQ(cloud->nyu40[0], 2);
  EXPECT_EQ(cloud->eigen13[7], 10);
  EXPECT_EQ(cloud->rio27[11], 27);
}

TEST(LabelledPly, AcceptsTypeAliasesAnyOrderAndExtraProperties) {
  TempDir dir;
  WriteRaw(dir / "a.ply",
           "ply\r\nformat ascii 1.0\r\nobj_info made by hand\r\nelement vertex 2\r\n"
           "property uint16 objectId\r\nproperty float64 z\r\nproperty int32 confidence\r\n"
           "property float32 y\r\nproperty float32 x\r\nproperty uint8 RIO27\r\nend_header\r\n"
           "7 3.0 99 2.0 1.0 27\r\n8 -3 99 -2 -1 0\r\n");
  auto cloud = ReadLabelledPly(dir / "a.ply");
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  EXPECT_EQ(cloud->points.xyz[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(cloud->points.xyz[1], Eigen::Vector3f(-1, -2, -3));
  EXPECT_EQ(cloud->object_id, (std::vector<std::int32_t>{7, 8}));
  EXPECT_EQ(cloud->rio27, (std::vector<std::uint8_t>{27, 0}));
  EXPECT_TRUE(cloud->global_id.empty());
  EXPECT_FALSE(cloud->points.has_color());
}

TEST(PointCloudPly, ReadsBigEndianWithDoublesAndAFaceElementBeforeTheVertices) {
  TempDir dir;
  std::string bytes =
      "ply\nformat binary_big_endian 1.0\nelement face 2\nproperty list uchar int vertex_indices\n"
      "property uchar flags\nelement vertex 2\nproperty double x\nproperty double y\n"
      "property double z\nproperty short extra\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nend_header\n";
  for (int f = 0; f < 2; ++f) {
    Append<std::uint8_t>(&bytes, 3);
    for (int v = 0; v < 3; ++v) Append<std::int32_t>(&bytes, v, true);
    Append<std::uint8_t>(&bytes, 1);
  }
  for (int i = 0; i < 2; ++i) {
    Append<double>(&bytes, 0.25 + i, true);
    Append<double>(&bytes, -4.5, true);
    Append<double>(&bytes, 1e3, true);
    Append<std::int16_t>(&bytes, -3, true);
    bytes += std::string{static_cast<char>(10 + i), 20, 30};
  }
  WriteRaw(dir / "be.ply", bytes);
  auto cloud = ReadPointCloudPly(dir / "be.ply");
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  ASSERT_EQ(cloud->size(), 2U);
  EXPECT_EQ(cloud->xyz[1], Eigen::Vector3f(1.25F, -4.5F, 1000.0F));
  EXPECT_EQ(cloud->rgb[1], (Rgb{11, 20, 30}));
}

TEST(PointCloudPly, ScalesFloatColoursFromZeroToOne) {
  TempDir dir;
  WriteRaw(dir / "f.ply",
           "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
           "property float z\nproperty float red\nproperty float green\nproperty float blue\n"
           "end_header\n0 0 0 1.0 0.5 0\n");
  auto cloud = ReadPointCloudPly(dir / "f.ply");
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  EXPECT_EQ(cloud->rgb[0], (Rgb{255, 128, 0}));
}

TEST(PointCloudPly, TruncatedBinaryBodySaysHowManyBytesAreMissing) {
  auto cloud = ReadPointCloudPly(TestData("io/truncated.ply"));
  EXPECT_EQ(cloud.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(cloud.status().message(),
              HasSubstr("truncated.ply: truncated binary body: expected 1200 bytes of vertex data, "
                        "found 800"));
}

TEST(PointCloudPly, TruncatedLabelledBinaryIsDataLoss) {
  TempDir dir;
  ASSERT_TRUE(WriteLabelledPly(dir / "l.ply", SampleLabelled()).ok());
  std::string bytes = testing::ReadRaw(dir / "l.ply");
  bytes.resize(bytes.size() - 5);
  WriteRaw(dir / "l.ply", bytes);
  EXPECT_EQ(ReadLabelledPly(dir / "l.ply").status().code(), StatusCode::kDataLoss);
}

TEST(PointCloudPly, AsciiHeaderThatPromisesMoreVerticesIsDataLoss) {
  TempDir dir;
  WriteRaw(dir / "a.ply",
           "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
           "property float z\nend_header\n0 0 0\n1 1 1\n2 2 2\n");
  auto cloud = ReadPointCloudPly(dir / "a.ply");
  EXPECT_EQ(cloud.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(cloud.status().message(), HasSubstr("truncated ascii body"));
}

TEST(PointCloudPly, AbsurdVertexCountIsRefusedBeforeAllocating) {
  TempDir dir;
  for (const char* format : {"binary_little_endian", "ascii"}) {
    WriteRaw(dir / "huge.ply", std::string("ply\nformat ") + format +
                                   " 1.0\nelement vertex 18446744073709551615\nproperty float x\n"
                                   "property float y\nproperty float z\nend_header\n0 0 0\n");
    EXPECT_EQ(ReadPointCloudPly(dir / "huge.ply").status().code(), StatusCode::kDataLoss) << format;
  }
}

TEST(PointCloudPly, AHugeElementWithoutPropertiesIsSkippedAtOnce) {
  TempDir dir;
  for (const char* format : {"binary_little_endian", "ascii"}) {
    WriteRaw(dir / "e.ply", std::string("ply\nformat ") + format +
                                " 1.0\nelement nothing 18446744073709551615\nelement vertex 0\n"
                                "property float x\nproperty float y\nproperty float z\nend_header\n");
    auto cloud = ReadPointCloudPly(dir / "e.ply");
    ASSERT_TRUE(cloud.ok()) << format << ": " << cloud.status().ToString();
    EXPECT_TRUE(cloud->empty());
  }
}

TEST(PointCloudPly, HugeListLengthInASkippedElementIsDataLoss) {
  TempDir dir;
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uint int vertex_indices\n"
      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  Append<std::uint32_t>(&bytes, 0xFFFFFFFFU);
  WriteRaw(dir / "list.ply", bytes);
  EXPECT_EQ(ReadPointCloudPly(dir / "list.ply").status().code(), StatusCode::kDataLoss);
}

TEST(PointCloudPly, RejectsMalformedHeaders) {
  TempDir dir;
  struct Case { const char* text; const char* message; };
  const Case cases[] = {
      {"PLY\nformat ascii 1.0\nend_header\n", "not a PLY file"},
      {"ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "bad element count '-3'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
       "no 'z' property"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n", "unknown property type 'half'"},
      {"ply\nformat ascii 2.0 x\nend_header\n", "bad format line"},
      {"ply\nelement vertex 0\nend_header\n", "no format line"},
      {"ply\nformat ascii 1.0\nelement face 0\nend_header\n", "no vertex element"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "property before any element"},
  };
  for (const Case& c : cases) {
    WriteRaw(dir / "bad.ply", c.text);
    auto cloud = ReadPointCloudPly(dir / "bad.ply");
    EXPECT_EQ(cloud.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_THAT(cloud.status().message(), HasSubstr(c.message)) << c.text;
  }
}

TEST(PointCloudPly, RejectsABadAsciiNumberNamingTheProperty) {
  TempDir dir;
  WriteRaw(dir / "a.ply",
           "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
           "property float z\nend_header\n0 0 0\n1 abc 1\n");
  auto cloud = ReadPointCloudPly(dir / "a.ply");
  EXPECT_THAT(cloud.status().message(), HasSubstr("vertex 1: property y: 'abc' is not a number"));
}

TEST(LabelledPly, RejectsANonIntegerObjectId) {
  TempDir dir;
  WriteRaw(dir / "a.ply",
           "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
           "property float z\nproperty float objectId\nend_header\n0 0 0 3.5\n");
  auto cloud = ReadLabelledPly(dir / "a.ply");
  EXPECT_THAT(cloud.status().message(), HasSubstr("vertex 0: objectId 3.5 is not a 32-bit integer"));
}

TEST(LabelledPly, PlainPlyIsNotALabelledPly) {
  TempDir dir;
  ASSERT_TRUE(WritePointCloudPly(dir / "p.ply", SampleCloud(true)).ok());
  auto cloud = ReadLabelledPly(dir / "p.ply");
  EXPECT_THAT(cloud.status().message(), HasSubstr("no objectId property"));
}

TEST(LabelledPly, WriterRejectsIdsThatDoNotFitUshort) {
  TempDir dir;
  LabelledCloud cloud = SampleLabelled();
  cloud.object_id[3] = 70000;
  Status s = WriteLabelledPly(dir / "l.ply", cloud);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("point 3: objectId 70000"));
  EXPECT_FALSE(std::filesystem::exists(dir / "l.ply"));
}

TEST(LabelledPly, WriterLeavesOutUnknownLabels) {
  TempDir dir;
  LabelledCloud cloud = SampleLabelled();
  cloud.global_id.clear();
  cloud.eigen13.clear();
  ASSERT_TRUE(WriteLabelledPly(dir / "l.ply", cloud, PlyEncoding::kAscii).ok());
  auto read = ReadLabelledPly(dir / "l.ply");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectLabelledEqual(cloud, *read);
}

TEST(ColouredPartsPly, EveryPartGetsItsOwnColour) {
  TempDir dir;
  const PointCloud a = SampleCloud(false);
  const PointCloud b = SampleCloud(true);
  ASSERT_TRUE(WriteColouredPartsPly(dir / "m.ply", {&a, &b}).ok());
  auto read = ReadPointCloudPly(dir / "m.ply");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ASSERT_EQ(read->size(), a.size() + b.size());
  EXPECT_EQ(read->rgb.front(), PartColour(0));
  EXPECT_EQ(read->rgb.back(), PartColour(1));
  EXPECT_EQ(read->xyz[a.size()], b.xyz[0]);
  EXPECT_EQ(WriteColouredPartsPly(dir / "n.ply", {&a, nullptr}).code(),
            StatusCode::kInvalidArgument);
}

TEST(ColouredPartsPly, TheFirstPartColoursAreDistinct) {
  std::set<Rgb> colours;
  for (std::size_t i = 0; i < 64; ++i) colours.insert(PartColour(i));
  EXPECT_EQ(colours.size(), 64U);
  EXPECT_EQ(PartColour(5), PartColour(5));
}

TEST(PlyFiles, EveryTruncationOfABinaryFileIsAnErrorNotACrash) {
  TempDir dir;
  LabelledCloud cloud = SampleLabelled();
  cloud.points.xyz.resize(6);
  cloud.points.rgb.resize(6);
  for (auto* v : {&cloud.object_id, &cloud.global_id}) v->resize(6);
  for (auto* v : {&cloud.nyu40, &cloud.eigen13, &cloud.rio27}) v->resize(6);
  ASSERT_TRUE(WriteLabelledPly(dir / "l.ply", cloud).ok());
  const std::string bytes = testing::ReadRaw(dir / "l.ply");
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    WriteRaw(dir / "cut.ply", bytes.substr(0, n));
    EXPECT_FALSE(ReadLabelledPly(dir / "cut.ply").ok()) << "prefix of " << n << " bytes";
  }
}

TEST(PlyFiles, CorruptedFilesNeverCrash) {
  TempDir dir;
  ASSERT_TRUE(WriteLabelledPly(dir / "b.ply", SampleLabelled()).ok());
  ASSERT_TRUE(WriteLabelledPly(dir / "a.ply", SampleLabelled(), PlyEncoding::kAscii).ok());
  std::mt19937 rng(11);
  for (const char* name : {"a.ply", "b.ply"}) {
    const std::string bytes = testing::ReadRaw(dir / name);
    std::uniform_int_distribution<std::size_t> where(0, bytes.size() - 1);
    std::uniform_int_distribution<int> value(0, 255);
    for (int trial = 0; trial < 300; ++trial) {
      std::string copy = bytes;
      for (int k = 0; k < 4; ++k) {
        // Half the corruptions hit the header, where they matter most.
        const std::size_t at = k % 2 == 0 ? where(rng) % 400 : where(rng);
        copy[at] = static_cast<char>(value(rng));
      }
      WriteRaw(dir / "x.ply", copy);
      auto read = ReadPlyVertices(dir / "x.ply");
      if (read.ok()) {
        EXPECT_LE(read->size(), copy.size());
      }
    }
  }
}

TEST(PlyFiles, MissingFileIsNotFoundAndNamesIt) {
  TempDir dir;
  auto cloud = ReadPointCloudPly(dir / "absent.ply");
  EXPECT_EQ(cloud.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(cloud.status().message(), HasSubstr("absent.ply"));
}

TEST(PlyFiles, WritingLeavesNoTemporaryFilesAndReplacesTheOldFile) {
  TempDir dir;
  ASSERT_TRUE(WritePointCloudPly(dir / "c.ply", SampleCloud(true)).ok());
  ASSERT_TRUE(WritePointCloudPly(dir / "c.ply", SampleCloud(false)).ok());
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
  EXPECT_FALSE(ReadPointCloudPly(dir / "c.ply")->has_color());
}

TEST(PlyFiles, WritingIntoAMissingFolderNamesTheFile) {
  TempDir dir;
  Status s = WritePointCloudPly(dir / "no" / "such" / "c.ply", SampleCloud(true));
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_THAT(s.message(), HasSubstr("c.ply"));
}

}  // namespace
}  // namespace sgalign

#include "sgalign/model/safetensors.h"

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/model/model_test_util.h"

namespace sgalign::model {
namespace {

using ::testing::HasSubstr;

// A file made of an explicit header text and data bytes, to write lying or broken files.
std::string RawFile(const std::string& header, const std::string& data) {
  std::string bytes(8, '\0');
  const std::uint64_t n = header.size();
  std::memcpy(bytes.data(), &n, 8);
  return bytes + header + data;
}

std::string FloatBytes(const std::vector<float>& values) {
  std::string bytes(values.size() * sizeof(float), '\0');
  std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

std::filesystem::path WriteBytes(const testing::TempDir& dir, const std::string& bytes) {
  const auto path = dir.path() / "weights.safetensors";
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

SafetensorsFile Example() {
  SafetensorsFile file;
  file.tensors["layer.weight"] = {{2, 3}, {1, 2, 3, 4, 5, 6}};
  file.tensors["layer.bias"] = {{2}, {-0.5F, 0.25F}};
  file.tensors["scalar"] = {{}, {7.0F}};
  file.tensors["empty"] = {{0, 4}, {}};
  file.metadata["format"] = "sgalign-model";
  file.metadata["training"] = R"({"seed": 3})";
  return file;
}

TEST(SafetensorsTest, RoundTripKeepsNamesShapesValuesAndMetadata) {
  testing::TempDir dir;
  const auto path = dir.path() / "w.safetensors";
  ASSERT_TRUE(WriteSafetensors(path, Example()).ok());
  StatusOr<SafetensorsFile> read = ReadSafetensors(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  const SafetensorsFile expected = Example();
  ASSERT_EQ(read->tensors.size(), expected.tensors.size());
  for (const auto& [name, tensor] : expected.tensors) {
    ASSERT_EQ(read->tensors.count(name), 1U) << name;
    EXPECT_EQ(read->tensors.at(name).shape, tensor.shape) << name;
    EXPECT_EQ(read->tensors.at(name).values, tensor.values) << name;
  }
  EXPECT_EQ(read->metadata, expected.metadata);
}

TEST(SafetensorsTest, WriterAlignsDataToEightBytes) {
  StatusOr<std::vector<std::byte>> bytes = SerializeSafetensors(Example());
  ASSERT_TRUE(bytes.ok());
  std::uint64_t header = 0;
  std::memcpy(&header, bytes->data(), 8);
  EXPECT_EQ(header % 8, 0U);
}

TEST(SafetensorsTest, ReadsAFileWrittenByHandLikeThePythonWriter) {
  testing::TempDir dir;
  // Tensors out of name order in the data section, header padded with spaces.
  const std::string header =
      R"({"b":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
      R"("a":{"dtype":"F32","shape":[1,1],"data_offsets":[8,12]},"__metadata__":{"k":"v"}})"
      "   ";
  const auto path = WriteBytes(dir, RawFile(header, FloatBytes({1.5F, -2.0F, 9.0F})));
  StatusOr<SafetensorsFile> read = ReadSafetensors(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->tensors.at("b").values, (std::vector<float>{1.5F, -2.0F}));
  EXPECT_EQ(read->tensors.at("a").values, (std::vector<float>{9.0F}));
  EXPECT_EQ(read->metadata.at("k"), "v");
}

TEST(SafetensorsTest, TruncatedDataIsDataLossNamingTheTensor) {
  testing::TempDir dir;
  StatusOr<std::vector<std::byte>> bytes = SerializeSafetensors(Example());
  ASSERT_TRUE(bytes.ok());
  std::string text(reinterpret_cast<const char*>(bytes->data()), bytes->size() - 4);
  StatusOr<SafetensorsFile> read = ReadSafetensors(WriteBytes(dir, text));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(read.status().message(), HasSubstr("weights.safetensors"));
  EXPECT_THAT(read.status().message(), HasSubstr("truncated"));
}

TEST(SafetensorsTest, TruncatedHeaderIsDataLoss) {
  testing::TempDir dir;
  StatusOr<std::vector<std::byte>> bytes = SerializeSafetensors(Example());
  ASSERT_TRUE(bytes.ok());
  const std::string text(reinterpret_cast<const char*>(bytes->data()), 20);
  StatusOr<SafetensorsFile> read = ReadSafetensors(WriteBytes(dir, text));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(read.status().message(), HasSubstr("header length"));
}

TEST(SafetensorsTest, FileShorterThanTheLengthPrefixIsDataLoss) {
  testing::TempDir dir;
  StatusOr<SafetensorsFile> read = ReadSafetensors(WriteBytes(dir, "abc"));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kDataLoss);
}

TEST(SafetensorsTest, HugeHeaderLengthIsRefusedWithoutAllocating) {
  testing::TempDir dir;
  std::string bytes(8, '\0');
  const std::uint64_t n = ~std::uint64_t{0} - 3;
  std::memcpy(bytes.data(), &n, 8);
  StatusOr<SafetensorsFile> read = ReadSafetensors(WriteBytes(dir, bytes + "{}"));
  ASSERT_FALSE(read.ok());
  EXPECT_THAT(read.status().message(), HasSubstr("exceeds"));
}

TEST(SafetensorsTest, OffsetsPastTheDataAreDataLossNamingTheTensor) {
  testing::TempDir dir;
  const std::string header = R"({"w":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})";
  StatusOr<SafetensorsFile> read =
      ReadSafetensors(WriteBytes(dir, RawFile(header, FloatBytes({1, 2}))));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(read.status().message(), HasSubstr("'w'"));
}

TEST(SafetensorsTest, OverlappingTensorsAreRefused) {
  testing::TempDir dir;
  const std::string header = R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                             R"("b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})";
  StatusOr<SafetensorsFile> read =
      ReadSafetensors(WriteBytes(dir, RawFile(header, FloatBytes({1, 2, 3}))));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(read.status().message(), HasSubstr("overlap"));
}

TEST(SafetensorsTest, BytesBelongingToNoTensorAreRefused) {
  testing::TempDir dir;
  const std::string header = R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})";
  StatusOr<SafetensorsFile> read =
      ReadSafetensors(WriteBytes(dir, RawFile(header, FloatBytes({1, 2}))));
  ASSERT_FALSE(read.ok());
  EXPECT_THAT(read.status().message(), HasSubstr("belong to no tensor"));
}

TEST(SafetensorsTest, ShapeDisagreeingWithItsBytesIsRefusedNamingTheTensor) {
  testing::TempDir dir;
  const std::string header = R"({"w":{"dtype":"F32","shape":[3,2],"data_offsets":[0,16]}})";
  StatusOr<SafetensorsFile> read =
      ReadSafetensors(WriteBytes(dir, RawFile(header, FloatBytes({1, 2, 3, 4}))));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(read.status().message(), HasSubstr("tensor 'w': shape [3, 2]"));
}

TEST(SafetensorsTest, ShapeWhoseProductOverflowsIsRefused) {
  testing::TempDir dir;
  const std::string header =
      R"({"w":{"dtype":"F32","shape":[4294967296,4294967296,16],"data_offsets":[0,0]}})";
  StatusOr<SafetensorsFile> read = ReadSafetensors(WriteBytes(dir, RawFile(header, "")));
  ASSERT_FALSE(read.ok());
  EXPECT_THAT(read.status().message(), HasSubstr("tensor 'w'"));
}

TEST(SafetensorsTest, OtherDtypesAreRefusedByName) {
  testing::TempDir dir;
  const std::string header = R"({"half":{"dtype":"F16","shape":[2],"data_offsets":[0,4]}})";
  StatusOr<SafetensorsFile> read = ReadSafetensors(WriteBytes(dir, RawFile(header, "abcd")));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kUnimplemented);
  EXPECT_THAT(read.status().message(), HasSubstr("tensor 'half': dtype F16"));
}

TEST(SafetensorsTest, MalformedHeadersAreInvalidArgument) {
  testing::TempDir dir;
  for (const std::string& header :
       {std::string("{not json"), std::string("[1,2]"),
        std::string(R"({"w":{"dtype":"F32","shape":[1]}})"),
        std::string(R"({"w":{"dtype":"F32","shape":[-1],"data_offsets":[0,0]}})"),
        std::string(R"({"w":{"dtype":"F32","shape":[1],"data_offsets":[4,0]}})"),
        std::string(R"({"__metadata__":{"k":3}})")}) {
    StatusOr<SafetensorsFile> read = ReadSafetensors(WriteBytes(dir, RawFile(header, "")));
    ASSERT_FALSE(read.ok()) << header;
    EXPECT_EQ(read.status().code(), StatusCode::kInvalidArgument) << header;
  }
}

TEST(SafetensorsTest, MissingFileIsNotFound) {
  testing::TempDir dir;
  StatusOr<SafetensorsFile> read = ReadSafetensors(dir.path() / "absent.safetensors");
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kNotFound);
}

TEST(SafetensorsTest, WriterRefusesValuesThatDisagreeWithTheShape) {
  SafetensorsFile file;
  file.tensors["w"] = {{2, 2}, {1, 2, 3}};
  StatusOr<std::vector<std::byte>> bytes = SerializeSafetensors(file);
  ASSERT_FALSE(bytes.ok());
  EXPECT_THAT(bytes.status().message(), HasSubstr("tensor 'w'"));
}

}  // namespace
}  // namespace sgalign::model

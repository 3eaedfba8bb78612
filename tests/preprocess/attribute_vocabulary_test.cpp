#include "sgalign/preprocess/attribute_vocabulary.h"

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>

namespace sgalign {
namespace {

SceneObject ObjectWith(std::int32_t id, AttributeMap attributes) {
  SceneObject o;
  o.id = id;
  o.attributes = std::move(attributes);
  return o;
}

std::vector<SceneGraph> TwoScenes() {
  SceneGraph a;
  a.scene_id = "a";
  a.objects.push_back(ObjectWith(1, {{"color", {"white", "brown"}}, {"material", {"wooden"}}}));
  a.objects.push_back(ObjectWith(2, {{"texture", {"white"}}}));
  SceneGraph b;
  b.scene_id = "b";
  b.objects.push_back(ObjectWith(1, {{"color", {"black"}}, {"shape", {"flat"}}}));
  return {a, b};
}

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (std::string("sgalign-vocab-") + info->name() + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::vector<std::string> TermStrings(const AttributeVocabulary& v) {
  std::vector<std::string> out;
  for (const auto& t : v.terms()) out.push_back(t.ToString());
  return out;
}

TEST(AttributeVocabularyTest, BuildIsSortedByKindThenWordAndKeepsKindsApart) {
  auto v = AttributeVocabulary::Build(TwoScenes(), VocabularyMode::kKindQualified);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(TermStrings(*v), (std::vector<std::string>{"color:black", "color:brown",
                                                       "color:white", "material:wooden",
                                                       "shape:flat", "texture:white"}));
  EXPECT_FALSE(v->is_flat());
}

TEST(AttributeVocabularyTest, BuildDoesNotDependOnSceneOrder) {
  auto scenes = TwoScenes();
  auto forward = AttributeVocabulary::Build(scenes, VocabularyMode::kKindQualified);
  std::swap(scenes[0], scenes[1]);
  auto backward = AttributeVocabulary::Build(scenes, VocabularyMode::kKindQualified);
  ASSERT_TRUE(forward.ok() && backward.ok());
  EXPECT_EQ(forward->terms(), backward->terms());
}

TEST(AttributeVocabularyTest, FlatModeMergesAWordAcrossKinds) {
  auto v = AttributeVocabulary::Build(TwoScenes(), VocabularyMode::kFlat);
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(TermStrings(*v), (std::vector<std::string>{"*:black", "*:brown", "*:flat",
                                                       "*:white", "*:wooden"}));
  EXPECT_TRUE(v->is_flat());
  EXPECT_EQ(v->Index("color", "white"), v->Index("texture", "white"));
}

TEST(AttributeVocabularyTest, EncodeCountsKnownWordsAndReportsUnknownOnes) {
  auto v = AttributeVocabulary::Build(TwoScenes(), VocabularyMode::kKindQualified);
  ASSERT_TRUE(v.ok());
  std::vector<float> row(static_cast<std::size_t>(v->size()), 0.0F);
  const AttributeMap attrs{{"color", {"white", "purple"}}, {"material", {"wooden"}},
                           {"size", {"tall"}}};
  EXPECT_EQ(v->Encode(attrs, row), 2);  // purple, tall
  EXPECT_EQ(row, (std::vector<float>{0, 0, 1, 1, 0, 0}));
}

TEST(AttributeVocabularyTest, KindSpecificTermWinsOverAnyKindTerm) {
  auto v = AttributeVocabulary::FromTerms({{"*", "white"}, {"color", "white"}});
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->Index("color", "white"), 1);
  EXPECT_EQ(v->Index("texture", "white"), 0);
  EXPECT_EQ(v->Index("texture", "black"), -1);
}

TEST(AttributeVocabularyTest, SaveAndLoadRoundTrip) {
  TempDir dir;
  auto v = AttributeVocabulary::Build(TwoScenes(), VocabularyMode::kKindQualified);
  ASSERT_TRUE(v.ok());
  const auto file = dir.path() / "attributes-v1.txt";
  ASSERT_TRUE(v->Save(file).ok());
  auto loaded = AttributeVocabulary::Load(file);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->terms(), v->terms());
  EXPECT_EQ(loaded->name(), "attributes-v1.txt");
  EXPECT_EQ(loaded->Fingerprint(), v->Fingerprint());
  EXPECT_EQ(loaded->Identity().substr(0, 21), "attributes-v1.txt v1 ");
}

TEST(AttributeVocabularyTest, FileStartsWithTheVersionHeaderAndListsOneTermALine) {
  auto v = AttributeVocabulary::FromTerms({{"color", "light brown"}, {"*", "wooden"}});
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->Serialize(), "# sgalign attribute vocabulary v1\ncolor:light brown\n*:wooden\n");
}

TEST(AttributeVocabularyTest, ParseAcceptsCommentsBlankLinesAndCrlf) {
  auto v = AttributeVocabulary::Parse(
      "# sgalign attribute vocabulary v1\r\n# colours\r\ncolor:red\r\n\r\nstate:open:ish\r\n", "x");
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(TermStrings(*v), (std::vector<std::string>{"color:red", "state:open:ish"}));
}

TEST(AttributeVocabularyTest, ParseRejectsBadFilesWithTheLine) {
  auto no_header = AttributeVocabulary::Parse("color:red\n", "v.txt");
  EXPECT_EQ(no_header.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(no_header.status().message().find("v.txt:1"), std::string::npos);

  auto no_colon = AttributeVocabulary::Parse("# sgalign attribute vocabulary v1\nred\n", "v.txt");
  EXPECT_EQ(no_colon.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(no_colon.status().message().find("v.txt:2"), std::string::npos);

  auto duplicate = AttributeVocabulary::Parse(
      "# sgalign attribute vocabulary v1\ncolor:red\ncolor:red\n", "v.txt");
  EXPECT_EQ(duplicate.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(duplicate.status().message().find("duplicates"), std::string::npos);

  auto empty_word =
      AttributeVocabulary::Parse("# sgalign attribute vocabulary v1\ncolor:\n", "v.txt");
  EXPECT_EQ(empty_word.status().code(), StatusCode::kInvalidArgument);

  EXPECT_EQ(AttributeVocabulary::Parse("", "v.txt").status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(AttributeVocabulary::Parse("# sgalign attribute vocabulary v2\n", "v.txt")
                .status()
                .code(),
            StatusCode::kInvalidArgument);
}

TEST(AttributeVocabularyTest, LoadOfAMissingFileIsNotFound) {
  TempDir dir;
  EXPECT_EQ(AttributeVocabulary::Load(dir.path() / "nope.txt").status().code(),
            StatusCode::kNotFound);
}

}  // namespace
}  // namespace sgalign

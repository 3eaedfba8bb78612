#include "sgalign/preprocess/feature_export.h"

#include <unistd.h>

#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "sgalign/core/predicates.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/npy.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            (std::string("sgalign-features-") + info->name() + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

PointCloud RandomBlob(const Eigen::Vector3f& centre, int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<float> g(0.0F, 0.2F);
  PointCloud c;
  for (int i = 0; i < n; ++i) c.xyz.push_back(centre + Eigen::Vector3f(g(gen), g(gen), g(gen)));
  return c;
}

// A scene with objects `ids` (all with enough points unless listed in `small`).
SceneGraph Scene(const std::string& id, const std::vector<std::int32_t>& ids,
                 const std::vector<std::int32_t>& small = {}) {
  SceneGraph g;
  g.scene_id = id;
  for (const std::int32_t oid : ids) {
    SceneObject o;
    o.id = oid;
    o.label = "box";
    const bool is_small = std::find(small.begin(), small.end(), oid) != small.end();
    o.points = RandomBlob(Eigen::Vector3f(static_cast<float>(oid), 0, 0), is_small ? 10 : 80,
                          static_cast<unsigned>(oid));
    o.attributes = {{"color", {oid % 2 == 0 ? "red" : "blue"}}};
    g.objects.push_back(std::move(o));
  }
  for (std::size_t i = 1; i < ids.size(); ++i) {
    g.relationships.push_back({ids[i], ids[0], *PredicateIndex("close by")});
  }
  return g;
}

AttributeVocabulary Vocab() {
  auto v = *AttributeVocabulary::FromTerms({{"color", "blue"}, {"color", "red"}});
  v.set_name("attributes-v1.txt");
  return v;
}

FeatureSet SmallSet() {
  const std::vector<SceneGraph> scenes{Scene("a", {1, 2, 3}), Scene("b", {2, 3, 4, 5}),
                                       Scene("c", {7, 8}, {8})};
  const std::vector<ScenePairSpec> pairs{{"a", "b", 0.4, {2, 3}}, {"b", "c", 0.2, {}}};
  FeatureSetBuildOptions options;
  options.features.num_points = 16;
  auto set = BuildFeatureSet(scenes, pairs, Vocab(), options);
  EXPECT_TRUE(set.ok()) << set.status().ToString();
  return *set;
}

TEST(FeatureSetTest, BuildSkipsTooSmallScenesWithTheirPairsAndMapsAnchorsToRows) {
  const std::vector<SceneGraph> scenes{Scene("a", {1, 2, 3}), Scene("b", {2, 3, 4, 5}, {3}),
                                       Scene("c", {7, 8}, {8})};
  const std::vector<ScenePairSpec> pairs{{"a", "b", 0.4, {2, 3}}, {"b", "c", 0.2, {}}};
  FeatureSetBuildOptions options;
  options.features.num_points = 16;
  options.threads = 2;
  FeatureSetReport report;
  auto set = BuildFeatureSet(scenes, pairs, Vocab(), options, &report);
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  ASSERT_EQ(set->scenes.size(), 2U);
  EXPECT_EQ(report.skipped_scenes, (std::vector<std::string>{"c"}));
  EXPECT_EQ(report.skipped_pairs, 1U);
  ASSERT_EQ(set->pairs.size(), 1U);
  // Object 3 was dropped from b (too few points): only object 2 remains an anchor, row 1 in a
  // and row 0 in b.
  EXPECT_EQ(set->pairs[0].anchors, (std::vector<std::array<int, 2>>{{1, 0}}));
  EXPECT_EQ(report.dropped_anchors, 1U);
  EXPECT_EQ(set->vocab_size, 2);
  EXPECT_EQ(set->vocabulary_terms, (std::vector<std::string>{"color:blue", "color:red"}));
  EXPECT_EQ(set->vocabulary.substr(0, 21), "attributes-v1.txt v1 ");
}

TEST(FeatureSetTest, BuildDoesNotDependOnTheNumberOfThreads) {
  const std::vector<SceneGraph> scenes{Scene("a", {1, 2, 3}), Scene("b", {2, 3, 4, 5}),
                                       Scene("d", {4, 5, 6})};
  FeatureSetBuildOptions one;
  one.features.num_points = 32;
  FeatureSetBuildOptions two = one;
  two.threads = 2;
  auto a = BuildFeatureSet(scenes, {}, Vocab(), one);
  auto b = BuildFeatureSet(scenes, {}, Vocab(), two);
  ASSERT_TRUE(a.ok() && b.ok());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(a->scenes[i].points, b->scenes[i].points);
}

TEST(FeatureSetTest, BuildRejectsPairsNamingUnknownScenesAndDuplicateIds) {
  const std::vector<SceneGraph> scenes{Scene("a", {1, 2})};
  const std::vector<ScenePairSpec> pairs{{"a", "zz", 0.5, {1}}};
  EXPECT_EQ(BuildFeatureSet(scenes, pairs, Vocab(), {}).status().code(),
            StatusCode::kInvalidArgument);
  const std::vector<SceneGraph> twice{Scene("a", {1, 2}), Scene("a", {3, 4})};
  EXPECT_EQ(BuildFeatureSet(twice, {}, Vocab(), {}).status().code(), StatusCode::kInvalidArgument);
}

TEST(FeatureExportTest, WriteThenReadGivesTheSameSet) {
  TempDir tmp;
  const FeatureSet set = SmallSet();
  const fs::path dir = tmp.path() / "features";
  ASSERT_TRUE(WriteFeatureSet(dir, set).ok());
  auto back = ReadFeatureSet(dir);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->num_points, 16);
  EXPECT_EQ(back->vocabulary, set.vocabulary);
  EXPECT_EQ(back->vocab_size, 2);
  EXPECT_EQ(back->vocabulary_terms, set.vocabulary_terms);
  EXPECT_EQ(back->options.num_points, 16);
  EXPECT_EQ(back->options.structure_edges, set.options.structure_edges);
  ASSERT_EQ(back->scenes.size(), set.scenes.size());
  for (std::size_t i = 0; i < set.scenes.size(); ++i) {
    const SceneFeatures& a = set.scenes[i];
    const SceneFeatures& b = back->scenes[i];
    EXPECT_EQ(b.scene_id, a.scene_id);
    EXPECT_EQ(b.object_ids, a.object_ids);
    EXPECT_EQ(b.points, a.points);
    EXPECT_EQ(b.centre, a.centre);
    EXPECT_EQ(b.structure, a.structure);
    EXPECT_EQ(b.relationships, a.relationships);
    EXPECT_EQ(b.attributes, a.attributes);
    EXPECT_EQ(b.edges, a.edges);
  }
  ASSERT_EQ(back->pairs.size(), set.pairs.size());
  EXPECT_EQ(back->pairs[0].src, set.pairs[0].src);
  EXPECT_EQ(back->pairs[0].ref, set.pairs[0].ref);
  EXPECT_DOUBLE_EQ(back->pairs[0].overlap, 0.4);
  EXPECT_EQ(back->pairs[0].anchors, set.pairs[0].anchors);
}

TEST(FeatureExportTest, ArraysHaveTheDocumentedTypesAndShapes) {
  TempDir tmp;
  const FeatureSet set = SmallSet();  // scenes a (3 objects) and b (4 objects), complete edges
  ASSERT_TRUE(WriteFeatureSet(tmp.path() / "f", set).ok());
  auto shape = [&](const char* name) { return ReadNpy(tmp.path() / "f" / name)->shape; };
  using Shape = std::vector<std::size_t>;
  EXPECT_EQ(shape("points.npy"), (Shape{7, 16, 3}));
  EXPECT_EQ(shape("centres.npy"), (Shape{2, 3}));
  EXPECT_EQ(shape("structure.npy"), (Shape{7, 3}));
  EXPECT_EQ(shape("relationships.npy"), (Shape{7, 41}));
  EXPECT_EQ(shape("attributes.npy"), (Shape{7, 2}));
  EXPECT_EQ(shape("object_ids.npy"), (Shape{7}));
  EXPECT_EQ(shape("edges.npy"), (Shape{6 + 12, 2}));
  EXPECT_EQ(ReadNpy(tmp.path() / "f" / "points.npy")->descr, "<f4");
  EXPECT_EQ(ReadNpy(tmp.path() / "f" / "edges.npy")->descr, "<i4");
  auto index = ReadFileBytes(tmp.path() / "f" / "index.json");
  ASSERT_TRUE(index.ok());
  EXPECT_NE(index->find("\"format\": \"sgalign-features\""), std::string::npos);
  EXPECT_NE(index->find("\"object_offset\": 3"), std::string::npos);
}

TEST(FeatureExportTest, RewritingReplacesAnEarlierSetButNotOtherDirectories) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "f";
  FeatureSet set = SmallSet();
  ASSERT_TRUE(WriteFeatureSet(dir, set).ok());
  set.pairs.clear();
  ASSERT_TRUE(WriteFeatureSet(dir, set).ok());
  EXPECT_TRUE(ReadFeatureSet(dir)->pairs.empty());

  const fs::path other = tmp.path() / "precious";
  fs::create_directories(other);
  std::ofstream(other / "notes.txt") << "keep me";
  const Status s = WriteFeatureSet(other, set);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(fs::exists(other / "notes.txt"));
  // No staging directories are left behind.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++entries;
  EXPECT_EQ(entries, 2);
}

TEST(FeatureExportTest, InconsistentSetIsRejectedBeforeWriting) {
  TempDir tmp;
  FeatureSet set = SmallSet();
  set.pairs[0].anchors.push_back({99, 0});
  EXPECT_EQ(WriteFeatureSet(tmp.path() / "f", set).code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(tmp.path() / "f"));
}

TEST(FeatureExportTest, ReadingADamagedSetFailsWithTheFile) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "f";
  ASSERT_TRUE(WriteFeatureSet(dir, SmallSet()).ok());
  // An array with the wrong shape.
  ASSERT_TRUE(WriteNpyFloat32(dir / "structure.npy", {6, 3}, std::vector<float>(18)).ok());
  auto bad_shape = ReadFeatureSet(dir);
  EXPECT_EQ(bad_shape.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad_shape.status().message().find("structure.npy"), std::string::npos);
  // A missing array.
  fs::remove(dir / "structure.npy");
  EXPECT_EQ(ReadFeatureSet(dir).status().code(), StatusCode::kNotFound);
  // No index.
  EXPECT_EQ(ReadFeatureSet(tmp.path() / "nothing").status().code(), StatusCode::kNotFound);
  // A wrong version.
  const fs::path other = tmp.path() / "g";
  ASSERT_TRUE(WriteFeatureSet(other, SmallSet()).ok());
  std::string index = *ReadFileBytes(other / "index.json");
  index.replace(index.find("\"version\": 1"), 12, "\"version\": 7");
  ASSERT_TRUE(WriteFileAtomically(other / "index.json", index).ok());
  auto version = ReadFeatureSet(other);
  EXPECT_EQ(version.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(version.status().message().find("version 7"), std::string::npos);
  // An edge pointing outside its scene.
  const fs::path third = tmp.path() / "h";
  ASSERT_TRUE(WriteFeatureSet(third, SmallSet()).ok());
  auto edges = ReadNpy(third / "edges.npy");
  std::vector<std::int32_t> e(edges->data.size() / 4);
  std::memcpy(e.data(), edges->data.data(), edges->data.size());
  e[0] = 50;
  ASSERT_TRUE(WriteNpyInt32(third / "edges.npy", edges->shape, e).ok());
  EXPECT_EQ(ReadFeatureSet(third).status().code(), StatusCode::kDataLoss);
}

}  // namespace
}  // namespace sgalign

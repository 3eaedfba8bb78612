#include "sgalign/io/node_link.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::ExpectScenesEqual;
using ::sgalign::testing::MakePlacedObject;
using ::sgalign::testing::ReadRaw;
using ::sgalign::testing::TempDir;
using ::sgalign::testing::WriteRaw;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Reads `text` from a real file, as a user's export would be read.
StatusOr<NodeLinkScene> ReadText(std::string_view text, std::string_view name = "graph.json") {
  TempDir dir;
  WriteRaw(dir / name, text);
  return ReadNodeLinkJson(dir / name);
}

// What networkx.node_link_data writes for a DiGraph (networkx < 3.4: "links").
constexpr std::string_view kDirected = R"({
  "directed": true, "multigraph": false, "graph": {"scene_id": "office"},
  "nodes": [
    {"id": 4, "label": "chair", "position": [1.0, 2.0, 0.45],
     "attributes": {"color": ["white"], "material": "plastic"}, "layer": 2},
    {"id": 1, "name": "floor", "bbox": {"min": [0, 0, -0.02], "max": [4, 3, 0]}},
    {"id": 9, "semantic_label": "table",
     "bounding_box": {"center": [2, 1, 0.4], "dimensions": [1.2, 0.8, 0.8],
                      "rotation": [0, -1, 0, 1, 0, 0, 0, 0, 1]}}
  ],
  "links": [
    {"source": 4, "target": 1, "predicate": "standing on", "weight": 0.5},
    {"source": 9, "target": 1, "relation": "Standing_On"},
    {"source": 4, "target": 9, "label": 6}
  ]
})";

TEST(NodeLinkJson, ReadsNetworkxNodeLinkData) {
  auto read = ReadText(kDirected);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_TRUE(read->notes.empty()) << ::testing::PrintToString(read->notes);
  const SceneGraph& g = read->scene;
  EXPECT_EQ(g.scene_id, "office");
  EXPECT_TRUE(g.IsGraphOnly());
  ASSERT_EQ(g.objects.size(), 3U);
  const SceneObject& chair = g.objects[0];
  EXPECT_EQ(chair.id, 4);
  EXPECT_EQ(chair.label, "chair");
  EXPECT_EQ(chair.centroid, Eigen::Vector3f(1.F, 2.F, 0.45F));
  EXPECT_EQ(chair.attributes, (AttributeMap{{"color", {"white"}}, {"material", {"plastic"}}}));
  EXPECT_EQ(g.objects[1].label, "floor");
  EXPECT_EQ(g.objects[2].label, "table");
  EXPECT_EQ(g.relationships, (std::vector<Relationship>{{4, 1, 15}, {9, 1, 15}, {4, 9, 6}}));
}

TEST(NodeLinkJson, BoxesFromMinMaxAndFromCentreSize) {
  auto read = ReadText(kDirected);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  const SceneObject& floor = read->scene.objects[1];
  ASSERT_TRUE(floor.box.has_value());
  EXPECT_FALSE(floor.centroid.has_value());
  EXPECT_EQ(floor.box->centre, Eigen::Vector3f(2, 1.5F, -0.01F));
  EXPECT_EQ(floor.box->size, Eigen::Vector3f(4, 3, 0.02F));
  EXPECT_EQ(floor.box->rotation, Eigen::Matrix3f::Identity());
  EXPECT_EQ(ObjectPosition(floor), Eigen::Vector3f(2, 1.5F, -0.01F));
  const SceneObject& table = read->scene.objects[2];
  ASSERT_TRUE(table.box.has_value());
  EXPECT_EQ(table.box->centre, Eigen::Vector3f(2, 1, 0.4F));
  EXPECT_EQ(table.box->size, Eigen::Vector3f(1.2F, 0.8F, 0.8F));
  EXPECT_EQ(table.box->rotation.col(0), Eigen::Vector3f(0, 1, 0));  // row by row in the file
}

// networkx >= 3.4 writes "edges"; graph.name names the scene.
TEST(NodeLinkJson, ReadsTheEdgesSpelling) {
  auto read = ReadText(R"({"directed": true, "multigraph": true, "graph": {"name": "kitchen"},
      "nodes": [{"id": 0, "class": "sink"}, {"id": 1, "category": "cabinet"}],
      "edges": [{"source": 0, "target": 1, "predicate": "attached to", "key": 0},
                {"source": 0, "target": 1, "predicate": "build in", "key": 1}]})");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->scene.scene_id, "kitchen");
  EXPECT_EQ(read->scene.objects[0].label, "sink");
  EXPECT_EQ(read->scene.objects[1].label, "cabinet");
  EXPECT_EQ(read->scene.relationships, (std::vector<Relationship>{{0, 1, 14}, {0, 1, 22}}));
}

TEST(NodeLinkJson, NumbersStringIdsInFileOrderAndSaysSo) {
  auto read = ReadText(R"({"directed": true, "graph": {},
      "nodes": [{"id": "O12", "label": "lamp"}, {"id": "O3", "label": "desk"}, {"id": 7,
                 "label": "floor"}],
      "links": [{"source": "O12", "target": "O3", "predicate": "standing on"},
                {"source": "O3", "target": 7, "predicate": "standing on"}]})");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  const SceneGraph& g = read->scene;
  ASSERT_EQ(g.objects.size(), 3U);
  EXPECT_EQ(g.objects[0].id, 1);
  EXPECT_EQ(g.objects[1].id, 2);
  EXPECT_EQ(g.objects[2].id, 3);
  EXPECT_EQ(g.relationships, (std::vector<Relationship>{{1, 2, 15}, {2, 3, 15}}));
  EXPECT_THAT(read->notes, ElementsAre(HasSubstr("numbered 1..n in file order")));
}

TEST(NodeLinkJson, AnUndirectedGraphHasEveryLinkInBothDirections) {
  auto read = ReadText(R"({"directed": false, "multigraph": false, "graph": {},
      "nodes": [{"id": 1, "label": "sofa"}, {"id": 2, "label": "table"}],
      "links": [{"source": 1, "target": 2, "predicate": "close by"}]})");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->scene.relationships, (std::vector<Relationship>{{1, 2, 6}, {2, 1, 6}}));
  EXPECT_THAT(read->notes, ElementsAre(HasSubstr("undirected graph")));
  // Without "directed", as networkx reads it: undirected.
  auto plain = ReadText(R"({"nodes": [{"id": 1, "label": "sofa"}, {"id": 2, "label": "table"}],
      "links": [{"source": 1, "target": 2, "predicate": "close by"}]})");
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_EQ(plain->scene.relationships.size(), 2U);
  EXPECT_THAT(plain->notes, ElementsAre(HasSubstr("no \"directed\" key")));
}

// Hydra-style geometric edges: not 3DSSG predicates, read as "none" and counted once.
TEST(NodeLinkJson, GeometricEdgeTypesBecomeNoneInOneNote) {
  auto read = ReadText(R"({"directed": true, "graph": {},
      "nodes": [{"id": 1, "label": "chair"}, {"id": 2, "label": "table"}, {"id": 3,
                 "label": "room"}],
      "links": [{"source": 1, "target": 2, "type": "spatial"},
                {"source": 2, "target": 1, "type": "spatial"},
                {"source": 1, "target": 3, "type": "interlayer"},
                {"source": 2, "target": 3},
                {"source": 1, "target": 2, "type": "close_by"}]})");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->scene.relationships,
            (std::vector<Relationship>{{1, 2, 0}, {2, 1, 0}, {1, 3, 0}, {2, 3, 0}, {1, 2, 6}}));
  EXPECT_THAT(read->notes, ElementsAre("4 links without a 3DSSG predicate read as \"none\": "
                                       "(no type) (1), interlayer (1), spatial (2)"));
}

TEST(NodeLinkJson, ANumericLabelIsItsNyu40ClassName) {
  auto read = ReadText(R"({"directed": true, "graph": {},
      "nodes": [{"id": 1, "label": 5}, {"id": 2, "label": 77}], "links": []})");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->scene.objects[0].label, "chair");
  EXPECT_EQ(read->scene.objects[0].nyu40, 5);
  EXPECT_EQ(read->scene.objects[1].label, "class-77");
  EXPECT_EQ(read->scene.objects[1].nyu40, 0);
}

TEST(NodeLinkJson, AttributesMayBeAListOfWords) {
  auto read = ReadText(R"({"directed": true, "graph": {},
      "nodes": [{"id": 1, "label": "cup", "attributes": ["red", "small"]}], "links": []})");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->scene.objects[0].attributes, (AttributeMap{{"other", {"red", "small"}}}));
}

TEST(NodeLinkJson, SceneIdFallsBackToTheFileStem) {
  auto read = ReadText(R"({"nodes": [{"id": 1, "label": "cup"}], "links": []})", "scan-17.json");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->scene.scene_id, "scan-17");
}

TEST(NodeLinkJson, AMissingLabelIsAnErrorNamingTheNode) {
  TempDir dir;
  WriteRaw(dir / "g.json", R"({"directed": true, "graph": {},
      "nodes": [{"id": 1, "label": "cup"}, {"id": "place-3", "layer": 3}], "links": []})");
  Status s = ReadNodeLinkJson(dir / "g.json").status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), ::testing::StartsWith((dir / "g.json").string() + ": "));
  EXPECT_THAT(s.message(), HasSubstr("node \"place-3\": no label (looked for \"label\""));
}

TEST(NodeLinkJson, ALinkToAnUnknownNodeNamesTheLinkIndex) {
  Status s = ReadText(R"({"directed": true, "graph": {},
      "nodes": [{"id": 1, "label": "cup"}, {"id": 2, "label": "table"}],
      "links": [{"source": 1, "target": 2}, {"source": 1, "target": "2"}]})")
                 .status();
  EXPECT_THAT(s.message(), HasSubstr("links[1]: target \"2\" is not a node"));
}

TEST(NodeLinkJson, RejectsMalformedValuesNamingTheNodeOrLink) {
  auto message = [](std::string_view nodes, std::string_view links = "[]") {
    return ReadText(fmt::format(R"({{"directed": true, "nodes": {}, "links": {}}})", nodes, links))
        .status()
        .message();
  };
  EXPECT_THAT(message(R"([{"id": 3, "label": "cup", "pos": [1, 2]}])"),
              HasSubstr("node 3: pos: expected an array of 3 numbers, found an array of 2"));
  EXPECT_THAT(
      message(R"([{"id": 3, "label": "cup", "bbox": {"min": [1, 1, 1], "max": [0, 2, 2]}}])"),
      HasSubstr("node 3: \"bbox\": min exceeds max"));
  EXPECT_THAT(message(R"([{"id": 3, "label": "cup", "box": {"centre": [1, 1, 1]}}])"),
              HasSubstr("node 3: \"box\": expected {\"min\", \"max\"} or {\"centre\", \"size\"}"));
  EXPECT_THAT(message(R"([{"id": 3, "label": ["cup"]}])"),
              HasSubstr("node 3: \"label\": expected a string or a class number, found array"));
  EXPECT_THAT(message(R"([{"id": 3, "label": "cup"}, {"id": 3, "label": "mug"}])"),
              HasSubstr("nodes[1]: node id 3 listed twice"));
  EXPECT_THAT(
      message(R"([{"id": 3, "label": "cup"}])", R"([{"source": 3, "target": 3, "predicate": 41}])"),
      HasSubstr("links[0]: predicate index 41 is outside 0..40"));
  EXPECT_THAT(message(R"([{"label": "cup"}])"), HasSubstr("nodes[0]: expected an object with an"));
  EXPECT_THAT(ReadText(R"({"nodes": [{"id": 1, "label": "a"}], "links": [], "edges": []})")
                  .status()
                  .message(),
              HasSubstr("both \"links\" and \"edges\""));
}

TEST(NodeLinkJson, TheDocumentedExampleReads) {
  auto read = ReadNodeLinkJson(testing::TestData("io/node-link-example.json"));
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  const SceneGraph& g = read->scene;
  EXPECT_EQ(g.scene_id, "office-graph");
  ASSERT_EQ(g.objects.size(), 4U);
  EXPECT_EQ(g.objects[3].label, "lamp");  // NYU40 class 35
  EXPECT_EQ(g.objects[2].box->rotation.col(0), Eigen::Vector3f(0, 1, 0));
  EXPECT_EQ(g.relationships,
            (std::vector<Relationship>{{2, 1, 15}, {3, 1, 15}, {2, 3, 6}, {4, 3, 15}, {2, 3, 0}}));
  EXPECT_THAT(read->notes, ElementsAre(HasSubstr("spatial (1)")));
}

TEST(NodeLinkJson, TheWriterOutputReadsBackAsTheSameScene) {
  TempDir dir;
  SceneGraph g;
  g.scene_id = "exported";
  SceneObject chair = MakePlacedObject(4, "chair", 1.5F);
  chair.attributes = {{"color", {"white", "grey"}}, {"shape", {"square"}}};
  chair.nyu40 = 5;
  chair.global_id = 5;
  SceneObject floor;
  floor.id = 1;
  floor.label = "floor \"main\"";
  floor.box = ObjectBox{Eigen::Vector3f(0.1F, 0.2F, -0.01F), Eigen::Vector3f(4, 3, 0.02F),
                        Eigen::Matrix3f::Identity()};
  SceneObject picture;
  picture.id = 12;
  picture.label = "picture";
  g.objects = {chair, floor, picture};
  g.relationships = {{4, 1, 15}, {4, 1, 6}, {12, 1, 0}, {1, 4, 8}};
  ASSERT_TRUE(WriteNodeLinkJson(dir / "out.json", g).ok());
  auto read = ReadNodeLinkJson(dir / "out.json");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_TRUE(read->notes.empty()) << ::testing::PrintToString(read->notes);
  ExpectScenesEqual(g, read->scene);
  const std::string text = ReadRaw(dir / "out.json");
  EXPECT_THAT(text, HasSubstr("\"links\""));
  EXPECT_THAT(text, HasSubstr("\"predicate\": \"standing on\""));
  EXPECT_EQ(text, SceneGraphToNodeLinkJson(g));  // deterministic
}

TEST(NodeLinkJson, TheWriterPlacesObjectsWithPointsAtTheirMean) {
  SceneGraph g;
  g.scene_id = "s";
  g.objects = {
      testing::MakeObject(1, "chair", 2, 0.F)};  // points (0, -0.37, 0), (0.1, -0.37, 0.001)
  auto read = ParseNodeLinkJson(SceneGraphToNodeLinkJson(g), "fallback");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_TRUE(read->scene.IsGraphOnly());
  ASSERT_TRUE(read->scene.objects[0].centroid.has_value());
  EXPECT_TRUE(read->scene.objects[0].centroid->isApprox(Eigen::Vector3f(0.05F, -0.37F, 0.0005F)));
}

TEST(NodeLinkJson, TheWriterRefusesNaNAndLeavesNoFile) {
  TempDir dir;
  SceneGraph g;
  g.objects = {MakePlacedObject(1, "chair", 0.F)};
  g.objects[0].box->size.y() = std::numeric_limits<float>::quiet_NaN();
  Status s = WriteNodeLinkJson(dir / "x.json", g);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("object 1 has a non-finite coordinate"));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.json"));
  g.objects[0].box->size.y() = 1.F;
  g.relationships = {{1, 1, 99}};
  EXPECT_EQ(WriteNodeLinkJson(dir / "x.json", g).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign

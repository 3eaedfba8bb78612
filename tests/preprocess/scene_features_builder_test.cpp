#include "sgalign/preprocess/scene_features_builder.h"

#include <algorithm>
#include <random>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "sgalign/core/predicates.h"
#include "sgalign/preprocess/convex_hull.h"

namespace sgalign {
namespace {

int P(std::string_view name) { return *PredicateIndex(name); }

// n points on the surface of an axis-aligned box.
PointCloud BoxSurface(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3f t(u(gen), u(gen), u(gen));
    const int axis = i % 3;
    t[axis] = (i / 3) % 2 == 0 ? 0.0F : 1.0F;
    cloud.xyz.push_back(lo + t.cwiseProduct(hi - lo));
  }
  return cloud;
}

SceneObject Object(std::int32_t id, std::string label, PointCloud points, AttributeMap attrs) {
  SceneObject o;
  o.id = id;
  o.label = std::move(label);
  o.points = std::move(points);
  o.attributes = std::move(attrs);
  return o;
}

// floor(1), table(2), chair(3) and a cup(4) with too few points.
SceneGraph Room() {
  SceneGraph g;
  g.scene_id = "room-0";
  g.objects.push_back(Object(1, "floor", BoxSurface({0, 0, -0.02F}, {4, 4, 0}, 800, 1),
                             {{"color", {"grey"}}}));
  g.objects.push_back(Object(2, "table", BoxSurface({1, 1, 0}, {2, 1.8F, 0.75F}, 300, 2),
                             {{"color", {"brown"}}, {"material", {"wooden"}}}));
  g.objects.push_back(Object(3, "chair", BoxSurface({2.2F, 1, 0}, {2.7F, 1.5F, 0.9F}, 120, 3),
                             {{"color", {"brown"}}, {"state", {"new"}}}));
  g.objects.push_back(Object(4, "cup", BoxSurface({1.5F, 1.5F, 0.75F}, {1.6F, 1.6F, 0.85F}, 30, 4),
                             {{"color", {"white"}}}));
  g.relationships = {{3, 1, P("standing on")}, {2, 1, P("standing on")},
                     {3, 2, P("close by")},    {3, 2, P("lower than")},
                     {4, 2, P("lying on")},    {3, 2, P("close by")}};
  return g;
}

AttributeVocabulary Vocab() {
  return *AttributeVocabulary::FromTerms(
      {{"color", "brown"}, {"color", "grey"}, {"color", "white"}, {"material", "wooden"}});
}

FeatureOptions Options() {
  FeatureOptions o;
  o.seed = 17;
  return o;
}

TEST(SceneFeaturesBuilderTest, ShapesFollowTheKeptObjects) {
  FeatureReport report;
  auto f = BuildSceneFeatures(Room(), Vocab(), Options(), &report);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->scene_id, "room-0");
  EXPECT_EQ(f->object_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(f->num_points, 512);
  EXPECT_EQ(f->points.rows(), 3 * 512);
  EXPECT_EQ(f->structure.rows(), 3);
  EXPECT_EQ(f->relationships.rows(), 3);
  EXPECT_EQ(f->relationships.cols(), 41);
  EXPECT_EQ(f->attributes.rows(), 3);
  EXPECT_EQ(f->attributes.cols(), 4);
  EXPECT_EQ(f->edges.size(), 6U);  // complete directed graph on 3 objects
  EXPECT_EQ(report.dropped_object_ids, (std::vector<std::int32_t>{4}));
}

TEST(SceneFeaturesBuilderTest, EachObjectsSamplesAreItsOwnPoints) {
  const SceneGraph room = Room();
  auto f = BuildSceneFeatures(room, Vocab(), Options());
  ASSERT_TRUE(f.ok());
  for (int row = 0; row < 3; ++row) {
    std::set<std::tuple<float, float, float>> own;
    for (const auto& p : room.objects[static_cast<std::size_t>(row)].points.xyz) {
      own.emplace(p.x(), p.y(), p.z());
    }
    std::set<std::tuple<float, float, float>> sampled;
    for (int k = 0; k < 512; ++k) {
      const auto p = f->points.row(row * 512 + k);
      ASSERT_TRUE(own.contains({p.x(), p.y(), p.z()})) << "row " << row << " sample " << k;
      sampled.emplace(p.x(), p.y(), p.z());
    }
    // Objects with fewer than 512 points have every point in their samples.
    const std::size_t n = room.objects[static_cast<std::size_t>(row)].points.size();
    EXPECT_EQ(sampled.size(), std::min<std::size_t>(n, 512));
  }
}

TEST(SceneFeaturesBuilderTest, CentreIsTheMeanOfTheKeptObjectsPoints) {
  const SceneGraph room = Room();
  auto f = BuildSceneFeatures(room, Vocab(), Options());
  ASSERT_TRUE(f.ok());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (int i = 0; i < 3; ++i) {
    for (const auto& p : room.objects[static_cast<std::size_t>(i)].points.xyz) {
      sum += p.cast<double>();
      ++count;
    }
  }
  const Eigen::Vector3f expected = (sum / count).cast<float>();
  EXPECT_TRUE(f->centre.isApprox(expected, 1e-5F)) << f->centre.transpose();
}

TEST(SceneFeaturesBuilderTest, StructureIsRootHullBarycentreMinusEach) {
  const SceneGraph room = Room();
  FeatureReport report;
  auto f = BuildSceneFeatures(room, Vocab(), Options(), &report);
  ASSERT_TRUE(f.ok());
  // Table and chair are both in 3 kept triples (the cup's is dropped); the table has the lower id.
  EXPECT_EQ(report.root_object_id, 2);
  const Eigen::Vector3f root = ConvexHullBarycentre(room.objects[1].points.xyz)->barycentre;
  for (int row = 0; row < 3; ++row) {
    const Eigen::Vector3f c =
        ConvexHullBarycentre(room.objects[static_cast<std::size_t>(row)].points.xyz)->barycentre;
    EXPECT_TRUE(f->structure.row(row).transpose().isApprox(root - c, 1e-6F) ||
                (root - c).norm() < 1e-6F)
        << "row " << row;
  }
  EXPECT_EQ(f->structure.row(1).norm(), 0.0F);
}

TEST(SceneFeaturesBuilderTest, RelationshipHistogramCountsKeptDistinctTriples) {
  FeatureReport report;
  auto f = BuildSceneFeatures(Room(), Vocab(), Options(), &report);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->relationships.row(0).sum(), 0.0F);               // floor: no outgoing
  EXPECT_EQ(f->relationships(1, P("standing on")), 1.0F);        // table; cup's "lying on" gone
  EXPECT_EQ(f->relationships.row(1).sum(), 1.0F);
  EXPECT_EQ(f->relationships(2, P("standing on")), 1.0F);        // chair
  EXPECT_EQ(f->relationships(2, P("close by")), 1.0F);           // duplicate counted once
  EXPECT_EQ(f->relationships(2, P("lower than")), 1.0F);
  EXPECT_EQ(f->relationships.row(2).sum(), 3.0F);
  EXPECT_EQ(report.relationships_kept, 4U);
  EXPECT_EQ(report.relationships_duplicate, 1U);
  EXPECT_EQ(report.relationships_dropped, 1U);
}

TEST(SceneFeaturesBuilderTest, AttributesAreABagOfWordsOverTheVocabulary) {
  FeatureReport report;
  auto f = BuildSceneFeatures(Room(), Vocab(), Options(), &report);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->attributes.row(0), Eigen::RowVector4f(0, 1, 0, 0));  // grey
  EXPECT_EQ(f->attributes.row(1), Eigen::RowVector4f(1, 0, 0, 1));  // brown, wooden
  EXPECT_EQ(f->attributes.row(2), Eigen::RowVector4f(1, 0, 0, 0));  // brown (+ unknown "new")
  EXPECT_EQ(report.unknown_attribute_words, 1);
}

TEST(SceneFeaturesBuilderTest, RelationshipEdgesOption) {
  FeatureOptions options = Options();
  options.structure_edges = StructureEdges::kRelationships;
  auto f = BuildSceneFeatures(Room(), Vocab(), options);
  ASSERT_TRUE(f.ok());
  using Edge = std::array<std::int32_t, 2>;
  EXPECT_EQ(f->edges, (std::vector<Edge>{{1, 0}, {2, 0}, {2, 1}}));
}

TEST(SceneFeaturesBuilderTest, ObjectsWithFewerThanFiftyPointsAreDropped) {
  SceneGraph room = Room();
  room.objects[3].points = BoxSurface({0, 0, 0}, {0.1F, 0.1F, 0.1F}, 49, 9);
  auto f = BuildSceneFeatures(room, Vocab(), Options());
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->num_objects(), 3);
  room.objects[3].points = BoxSurface({0, 0, 0}, {0.1F, 0.1F, 0.1F}, 50, 9);
  f = BuildSceneFeatures(room, Vocab(), Options());
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->num_objects(), 4);
  EXPECT_EQ(f->relationships(3, P("lying on")), 1.0F);
}

TEST(SceneFeaturesBuilderTest, SceneWithFewerThanTwoKeptObjectsIsRejected) {
  SceneGraph room = Room();
  room.objects.resize(1);
  room.objects.push_back(Object(9, "cup", BoxSurface({0, 0, 0}, {0.1F, 0.1F, 0.1F}, 10, 5), {}));
  room.relationships.clear();
  auto f = BuildSceneFeatures(room, Vocab(), Options());
  EXPECT_EQ(f.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(f.status().message().find("only 1 of 2 objects"), std::string::npos)
      << f.status().message();
  EXPECT_NE(f.status().message().find("room-0"), std::string::npos);
}

TEST(SceneFeaturesBuilderTest, BadGraphsAreRejectedWithTheReason) {
  SceneGraph unknown_id = Room();
  unknown_id.relationships.push_back({3, 99, P("left")});
  auto a = BuildSceneFeatures(unknown_id, Vocab(), Options());
  EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(a.status().message().find("99"), std::string::npos);

  SceneGraph bad_predicate = Room();
  bad_predicate.relationships.push_back({3, 2, 41});
  EXPECT_EQ(BuildSceneFeatures(bad_predicate, Vocab(), Options()).status().code(),
            StatusCode::kInvalidArgument);

  SceneGraph duplicate = Room();
  duplicate.objects[2].id = 2;
  EXPECT_EQ(BuildSceneFeatures(duplicate, Vocab(), Options()).status().code(),
            StatusCode::kInvalidArgument);

  SceneGraph non_finite = Room();
  non_finite.objects[0].points.xyz[5].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(BuildSceneFeatures(non_finite, Vocab(), Options()).status().code(),
            StatusCode::kInvalidArgument);
  // The invariant frame computes no hull (which rejected it above), and still rejects it.
  FeatureOptions invariant = Options();
  invariant.frame = FeatureFrame::kInvariant;
  const auto rejected = BuildSceneFeatures(non_finite, Vocab(), invariant);
  EXPECT_EQ(rejected.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(rejected.status().message().find("non-finite"), std::string::npos);

  FeatureOptions bad = Options();
  bad.num_points = 0;
  EXPECT_EQ(BuildSceneFeatures(Room(), Vocab(), bad).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(SceneFeaturesBuilderTest, DeterministicAndIndependentOfObjectOrder) {
  auto a = BuildSceneFeatures(Room(), Vocab(), Options());
  auto b = BuildSceneFeatures(Room(), Vocab(), Options());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->points, b->points);

  SceneGraph reversed = Room();
  std::reverse(reversed.objects.begin(), reversed.objects.end());
  auto r = BuildSceneFeatures(reversed, Vocab(), Options());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->object_ids, (std::vector<std::int32_t>{3, 2, 1}));
  for (int row = 0; row < 3; ++row) {
    EXPECT_EQ(r->points.middleRows((2 - row) * 512, 512), a->points.middleRows(row * 512, 512));
    EXPECT_EQ(r->relationships.row(2 - row), a->relationships.row(row));
    EXPECT_EQ(r->structure.row(2 - row), a->structure.row(row));
  }

  FeatureOptions other = Options();
  other.seed = 18;
  auto c = BuildSceneFeatures(Room(), Vocab(), other);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(c->points, a->points);
}

// Two builds of one scene that sample alike share the samples (the invariant model's build and
// the pose search's world-frame one): the second gives the features it would give alone, and
// samples drawn otherwise are not used but replaced.
TEST(SceneFeaturesBuilderTest, SamplesDrawnByAnotherBuildGiveTheSameFeatures) {
  FeatureOptions invariant = Options();
  invariant.frame = FeatureFrame::kInvariant;
  SceneSamples samples;
  auto first = BuildSceneFeatures(Room(), Vocab(), invariant, nullptr, &samples);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_EQ(samples.objects.size(), 3U);
  EXPECT_EQ(samples.num_points, invariant.num_points);
  EXPECT_EQ(samples.objects[0].size(), static_cast<std::size_t>(invariant.num_points));

  FeatureOptions world = Options();
  world.structure_edges = StructureEdges::kRelationships;
  const SceneSamples kept = samples;
  auto shared = BuildSceneFeatures(Room(), Vocab(), world, nullptr, &samples);
  auto alone = BuildSceneFeatures(Room(), Vocab(), world);
  ASSERT_TRUE(shared.ok() && alone.ok());
  EXPECT_EQ(shared->points, alone->points);
  EXPECT_EQ(shared->structure, alone->structure);
  EXPECT_EQ(shared->object_centres, alone->object_centres);
  EXPECT_EQ(samples.objects, kept.objects);  // used, not redrawn

  FeatureOptions fewer = world;
  fewer.num_points = 64;
  auto other = BuildSceneFeatures(Room(), Vocab(), fewer, nullptr, &samples);
  auto other_alone = BuildSceneFeatures(Room(), Vocab(), fewer);
  ASSERT_TRUE(other.ok() && other_alone.ok());
  EXPECT_EQ(other->points, other_alone->points);
  EXPECT_EQ(samples.num_points, 64);  // drawn for this build, and kept for the next
  EXPECT_EQ(samples.objects[0].size(), 64U);
}

// Each object's radius is the largest distance of its samples from its centre in the scene's
// frame, for both frames: the invariant samples sit in the object's own frame, where their
// distance from the scene's origin says nothing of the object's size.
TEST(SceneFeaturesBuilderTest, ObjectRadiiAreTheSamplesReachFromTheCentreInBothFrames) {
  SceneGraph far = Room();
  for (auto& o : far.objects) {
    for (auto& p : o.points.xyz) p += Eigen::Vector3f(40.F, -25.F, 0.F);
  }
  FeatureOptions invariant = Options();
  invariant.frame = FeatureFrame::kInvariant;
  auto world = BuildSceneFeatures(far, Vocab(), Options());
  auto inv = BuildSceneFeatures(far, Vocab(), invariant);
  ASSERT_TRUE(world.ok() && inv.ok());
  ASSERT_EQ(world->object_radii.size(), 3U);
  ASSERT_EQ(inv->object_radii.size(), 3U);
  for (int row = 0; row < 3; ++row) {
    float reach = 0.F;
    for (int k = 0; k < world->num_points; ++k) {
      reach = std::max(reach, (world->points.row(row * world->num_points + k) -
                               world->object_centres.row(row))
                                  .norm());
    }
    EXPECT_NEAR(world->object_radii[static_cast<std::size_t>(row)], reach, 1e-4F) << row;
    EXPECT_NEAR(inv->object_radii[static_cast<std::size_t>(row)], reach, 1e-4F) << row;
    EXPECT_LT(reach, 3.F) << row;  // the floor's half diagonal, not the 47 m to the origin
  }
}

TEST(SceneFeaturesBuilderTest, TranslatingTheSceneLeavesStructureAndMetaFeaturesUnchanged) {
  // Coordinates on a 2^-16 m grid, so that the translated scene is an exact translation in
  // float (the shift is on the grid too): the features may then differ only by rounding.
  SceneGraph room = Room();
  for (auto& o : room.objects) {
    for (auto& p : o.points.xyz) p = (p * 65536.0F).array().round().matrix() / 65536.0F;
  }
  const Eigen::Vector3f shift(12.5F, -3.25F, 0.75F);
  SceneGraph moved = room;
  for (auto& o : moved.objects) {
    for (auto& p : o.points.xyz) p += shift;
  }
  auto a = BuildSceneFeatures(room, Vocab(), Options());
  auto b = BuildSceneFeatures(moved, Vocab(), Options());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT((b->structure - a->structure).cwiseAbs().maxCoeff(), 1e-5F);
  EXPECT_LT((b->points.rowwise() - shift.transpose() - a->points).cwiseAbs().maxCoeff(), 1e-5F);
  EXPECT_EQ(b->relationships, a->relationships);
  EXPECT_EQ(b->attributes, a->attributes);
  EXPECT_EQ(b->edges, a->edges);
  EXPECT_LT((b->centre - a->centre - shift).norm(), 1e-4F);
}

}  // namespace
}  // namespace sgalign

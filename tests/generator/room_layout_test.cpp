// Rooms and their scans: object counts, identical copies of one design (the paper's main
// failure case), relationships that agree with the geometry, and deterministic random streams.
#include "sgalign/generator/room_layout.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "sgalign/core/predicates.h"
#include "sgalign/generator/catalogue.h"
#include "sgalign/generator/relationships.h"
#include "sgalign/io/rscan.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign::generator {
namespace {

using sgalign::testing::TinyBenchmark;

TEST(Rng, SameSeedSameSequenceAndDerivedStreamsDiffer) {
  Rng a(42), b(42), c(43);
  std::vector<std::uint64_t> sa, sb, sc;
  for (int k = 0; k < 16; ++k) {
    sa.push_back(a.NextU64());
    sb.push_back(b.NextU64());
    sc.push_back(c.NextU64());
  }
  EXPECT_EQ(sa, sb);
  EXPECT_NE(sa, sc);
  EXPECT_EQ(DeriveSeed(1, {2, 3}), DeriveSeed(1, {2, 3}));
  EXPECT_NE(DeriveSeed(1, {2, 3}), DeriveSeed(1, {3, 2}));
  Rng r(7);
  for (int k = 0; k < 1000; ++k) {
    const int v = r.UniformInt(-3, 5);
    ASSERT_GE(v, -3);
    ASSERT_LE(v, 5);
  }
  const auto picked = SampleWithoutReplacement(r, 100, 30);
  ASSERT_EQ(picked.size(), 30U);
  EXPECT_TRUE(std::is_sorted(picked.begin(), picked.end()));
  EXPECT_EQ(std::set<std::size_t>(picked.begin(), picked.end()).size(), 30U);
}

TEST(GenerateRoom, HasStructureUniqueIdsAndTheRealObjectCountRange) {
  LayoutParams params;
  std::vector<double> counts;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    Rng rng(seed);
    const RoomType type = DrawRoomType(rng);
    const Room room = GenerateRoom(type, params, rng);
    const int n = static_cast<int>(room.objects.size());
    ASSERT_GE(n, params.min_objects);
    ASSERT_LE(n, params.max_objects);
    counts.push_back(n);
    std::vector<std::int32_t> ids;
    int walls = 0, floors = 0;
    for (const PlacedObject& o : room.objects) {
      ids.push_back(o.id);
      walls += o.label == Label::kWall;
      floors += o.label == Label::kFloor;
    }
    std::sort(ids.begin(), ids.end());
    std::vector<std::int32_t> expected(ids.size());
    std::iota(expected.begin(), expected.end(), 1);
    EXPECT_EQ(ids, expected) << "ids are a permutation of 1..N";
    EXPECT_GE(walls, 4);
    EXPECT_EQ(floors, 1);
  }
  std::sort(counts.begin(), counts.end());
  EXPECT_GT(counts[counts.size() / 2], 17);
  EXPECT_LT(counts[counts.size() / 2], 40);
}

// Several objects of a room built from one design: same shape, colour and words.
TEST(GenerateRoom, PlacesIdenticalCopiesOfOneDesign) {
  int rooms_with_copies = 0, rooms_with_four = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    Rng rng(seed);
    const Room room = GenerateRoom(DrawRoomType(rng), LayoutParams{}, rng);
    std::map<const ObjectDesign*, int> uses;
    for (const PlacedObject& o : room.objects) {
      if (!IsStructural(o.label)) ++uses[o.design.get()];
    }
    int most = 0;
    for (const auto& [design, n] : uses) most = std::max(most, n);
    rooms_with_copies += most >= 2;
    rooms_with_four += most >= 4;
  }
  EXPECT_GT(rooms_with_copies, 20);
  EXPECT_GT(rooms_with_four, 3);
}

// In the written files: objects of one scan with the same label and words whose point sets
// have the same height and size, i.e. indistinguishable but for where they are.
TEST(GeneratedScans, ContainIdenticalDuplicateObjects) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto scans = LoadRScanRoot(bench.root() / "3DSSG" / "objects.json", bench.root() / "3DSSG" / "relationships.json",
                             bench.root() / "3RScan");
  ASSERT_TRUE(scans.ok());
  int duplicate_pairs = 0;
  std::set<std::string> scans_with_duplicates;
  for (const SceneGraph& g : *scans) {
    for (std::size_t i = 0; i < g.objects.size(); ++i) {
      for (std::size_t j = i + 1; j < g.objects.size(); ++j) {
        const SceneObject& a = g.objects[i];
        const SceneObject& b = g.objects[j];
        if (a.label != b.label || a.attributes != b.attributes || a.label == "wall" || a.label == "object") continue;
        if (a.points.size() < 100 || b.points.size() < 100) continue;
        Eigen::AlignedBox3f ba, bb;
        for (const auto& p : a.points.xyz) ba.extend(p);
        for (const auto& p : b.points.xyz) bb.extend(p);
        const float height = std::abs(ba.sizes().z() - bb.sizes().z());
        const float ratio = static_cast<float>(std::min(a.points.size(), b.points.size())) /
                            static_cast<float>(std::max(a.points.size(), b.points.size()));
        if (height < 0.03F && ratio > 0.8F) {
          ++duplicate_pairs;
          scans_with_duplicates.insert(g.scene_id);
        }
      }
    }
  }
  EXPECT_GT(duplicate_pairs, 5);
  EXPECT_GE(scans_with_duplicates.size(), 3U);
}

TEST(GeneratedScans, RelationshipsAgreeWithTheGeometryAndComeInInversePairs) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto scans = LoadRScanRoot(bench.root() / "3DSSG" / "objects.json", bench.root() / "3DSSG" / "relationships.json",
                             bench.root() / "3RScan");
  ASSERT_TRUE(scans.ok());
  const int left = *PredicateIndex("left"), right = *PredicateIndex("right");
  const int standing = *PredicateIndex("standing on"), higher = *PredicateIndex("higher than");
  const int same_type = *PredicateIndex("same object type");
  double relationships = 0, objects = 0;
  for (const SceneGraph& g : *scans) {
    relationships += static_cast<double>(g.relationships.size());
    objects += static_cast<double>(g.objects.size());
    std::set<std::tuple<int, int, int>> edges;
    for (const Relationship& r : g.relationships) edges.insert({r.subject_id, r.object_id, r.predicate});
    std::map<std::int32_t, Eigen::AlignedBox3f> box;
    for (const SceneObject& o : g.objects) {
      for (const auto& p : o.points.xyz) box[o.id].extend(p);
    }
    for (const Relationship& r : g.relationships) {
      ASSERT_TRUE(IsValidPredicate(r.predicate));
      ASSERT_NE(r.subject_id, r.object_id);
      if (r.predicate == left) {
        EXPECT_TRUE(edges.count({r.object_id, r.subject_id, right})) << g.scene_id;
      }
      if (r.predicate == same_type) {
        EXPECT_EQ(g.FindObject(r.subject_id)->label, g.FindObject(r.object_id)->label);
        EXPECT_TRUE(edges.count({r.object_id, r.subject_id, same_type}));
      }
      const Eigen::AlignedBox3f& s = box[r.subject_id];
      const Eigen::AlignedBox3f& o = box[r.object_id];
      // Resting things sit on top of their support's lowest part (scan frames are level).
      if (r.predicate == standing) {
        EXPECT_GT(s.min().z(), o.min().z() - 0.05F) << g.scene_id;
      }
      if (r.predicate == higher) {
        EXPECT_GT(s.min().z(), o.max().z() - 0.05F) << g.scene_id;
      }
    }
  }
  ASSERT_GT(objects, 0);
  EXPECT_GE(relationships / objects, 8.0) << "3DSSG has 10-13 relationships per object";
  EXPECT_LE(relationships / objects, 14.0);
}

}  // namespace
}  // namespace sgalign::generator

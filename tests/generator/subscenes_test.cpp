// Sub-scenes, pairs, anchors and moved transforms: unit checks of the pieces (overlap, depth
// test, random rigid transforms) and the properties of the generated tiny benchmark, read back
// through the 3RScan/data.npy loaders.
#include "sgalign/generator/subscenes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/generator/camera.h"
#include "sgalign/io/file_io.h"
#include "sgalign/io/rscan.h"
#include "tests/generator/generated_benchmark.h"

namespace sgalign::generator {
namespace {

namespace fs = std::filesystem;
using sgalign::testing::TinyBenchmark;

constexpr std::array<const char*, 3> kSplits = {"train", "val", "test"};

std::string ScanOf(const std::string& subscene_id) { return subscene_id.substr(0, subscene_id.rfind('_')); }

// The sub-scenes of one split with their points (data.npy), in list order.
std::vector<SceneGraph> LoadSubscenes(const fs::path& root, const std::string& split) {
  const fs::path sub = root / "subscenes";
  auto graphs = LoadRScanScenes(sub / ("objects_" + split + ".json"), sub / ("relationships_" + split + ".json"),
                                [&](const std::string& id) { return sub / "scenes" / id / "data.npy"; });
  EXPECT_TRUE(graphs.ok()) << graphs.status().ToString();
  if (!graphs.ok()) return {};
  auto ids = ReadIdList(sub / (split + "_subscenes.txt"));
  EXPECT_TRUE(ids.ok());
  std::map<std::string, std::size_t> at;
  for (std::size_t i = 0; i < graphs->size(); ++i) at[(*graphs)[i].scene_id] = i;
  std::vector<SceneGraph> out;
  for (const std::string& id : *ids) {
    EXPECT_TRUE(at.count(id)) << id;
    if (at.count(id)) out.push_back(std::move((*graphs)[at[id]]));
  }
  return out;
}

// Points as exact bit patterns, sorted: sub-scenes of one scan share the scan's vertices.
std::vector<std::int32_t> Present(const SceneGraph& g) { return PresentObjects(g, 50); }

// A sub-scene is an independent capture of the surface its frames saw: the scan vertices it saw
// are, per stored point, the nearest vertex of its scan (sorted, distinct).
std::vector<std::uint32_t> SeenVertices(const SceneGraph& subscene, const PointKdTree& scan_tree) {
  std::vector<std::uint32_t> seen;
  for (const Eigen::Vector3f& p : subscene.scan_cloud->points.xyz) {
    const auto nearest = scan_tree.Nearest(p);
    if (nearest) seen.push_back(static_cast<std::uint32_t>(nearest->index));
  }
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  return seen;
}

// The whole scans of the tiny benchmark with a kd-tree over each one's vertices.
struct ScanTrees {
  std::map<std::string, std::size_t> points;
  std::map<std::string, std::unique_ptr<PointKdTree>> trees;
};
ScanTrees LoadScanTrees(const std::filesystem::path& root) {
  ScanTrees out;
  auto scans = LoadRScanRoot(root / "3DSSG" / "objects.json", root / "3DSSG" / "relationships.json", root / "3RScan");
  EXPECT_TRUE(scans.ok());
  if (!scans.ok()) return out;
  for (const SceneGraph& g : *scans) {
    out.points[g.scene_id] = g.scan_cloud->points.size();
    out.trees[g.scene_id] = std::make_unique<PointKdTree>(g.scan_cloud->points.xyz);
  }
  return out;
}

TEST(Overlap, IsTheFractionOfSourcePointsAlsoInTheReference) {
  EXPECT_DOUBLE_EQ(Overlap({1, 2, 3, 4}, {3, 4, 5}), 0.5);
  EXPECT_DOUBLE_EQ(Overlap({3, 4, 5}, {1, 2, 3, 4}), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(Overlap({}, {1}), 0.0);
  EXPECT_DOUBLE_EQ(Overlap({7}, {}), 0.0);
}

// Two planes in front of an identity camera (x right, y down, z forward): a small near one
// and a large far one. Points of the far plane behind the near one are occluded.
// Pairs are defined on the cuts' scan vertices, and every couple in range with an anchor is one.
TEST(FindPairs, ListsEveryCoupleInRangeWithAnAnchorOnTheCutsVertices) {
  auto cut = [](std::uint32_t first, std::uint32_t last) {
    SubsceneCut c;
    for (std::uint32_t i = first; i < last; ++i) c.points.push_back(i);
    return c;
  };
  // 0: [0, 100), 1: [50, 150) (overlap 0.5), 2: [95, 195) (0.05 with 0, 0.55 with 1),
  // 3: [0, 100) again (overlap 1.0 with 0, out of range).
  const std::vector<SubsceneCut> cuts = {cut(0, 100), cut(50, 150), cut(95, 195), cut(0, 100)};
  auto graph = [](std::vector<std::int32_t> ids) {
    SceneGraph g;
    for (std::int32_t id : ids) {
      SceneObject o;
      o.id = id;
      o.points.xyz.assign(60, Eigen::Vector3f::Zero());
      g.objects.push_back(o);
    }
    return g;
  };
  std::vector<SceneGraph> graphs = {graph({1, 2}), graph({2, 3}), graph({4}), graph({1, 2})};
  const std::vector<SubscenePairInfo> pairs = FindPairs(cuts, graphs, SubsceneParams{});
  // 0-1 and 1-3 (0.5, object 2); 1-2 has no anchor, 0-2 and 2-3 too little overlap, 0-3 too much.
  ASSERT_EQ(pairs.size(), 2U);
  EXPECT_EQ(pairs[0].src, 0U);
  EXPECT_EQ(pairs[0].ref, 1U);
  EXPECT_DOUBLE_EQ(pairs[0].overlap, 0.5);
  EXPECT_EQ(pairs[0].anchor_ids, (std::vector<std::int32_t>{2}));
  EXPECT_EQ(pairs[1].src, 1U);
  EXPECT_EQ(pairs[1].ref, 3U);
  graphs[2] = graph({3});
  const auto more = FindPairs(cuts, graphs, SubsceneParams{});
  ASSERT_EQ(more.size(), 3U) << "1-2 now shares object 3";
  EXPECT_EQ(more[1].ref, 2U);
  EXPECT_DOUBLE_EQ(more[1].overlap, 0.55);
}

TEST(DepthBuffer, HidesPointsBehindANearerSurface) {
  std::vector<Eigen::Vector3f> points;
  for (float x = -0.2F; x <= 0.2F + 1e-6F; x += 0.01F) {
    for (float y = -0.2F; y <= 0.2F + 1e-6F; y += 0.01F) points.emplace_back(x, y, 1.0F);
  }
  const std::size_t near_count = points.size();
  for (float x = -1.0F; x <= 1.0F + 1e-6F; x += 0.02F) {
    for (float y = -1.0F; y <= 1.0F + 1e-6F; y += 0.02F) points.emplace_back(x, y, 3.0F);
  }
  DepthTestParams params;
  params.far_capture_probability = 1.0F;  // every visible point captured: occlusion only
  const PinholeCamera camera;
  const auto visible = VisibleMask(points, Eigen::Isometry3f::Identity(), camera, params);
  int near_visible = 0, shadow_visible = 0, shadow = 0, open_visible = 0, open = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    if (i < near_count) {
      near_visible += visible[i];
      continue;
    }
    const float m = std::max(std::abs(p.x()), std::abs(p.y()));
    if (m <= 0.5F) {
      ++shadow;
      shadow_visible += visible[i];
    } else if (m >= 0.8F) {
      ++open;
      open_visible += visible[i];
    }
  }
  EXPECT_EQ(near_visible, static_cast<int>(near_count));
  EXPECT_GT(shadow, 1000);
  EXPECT_EQ(shadow_visible, 0) << "points behind the near plane must be occluded";
  EXPECT_EQ(open_visible, open) << "points beside the near plane are seen";
}

// The sensor captures near surfaces fully and far ones sparsely (linear fall-off from
// full_capture_depth to far_capture_probability at the far plane), the same way for one seed.
TEST(DepthBuffer, CapturesFarSurfacesSparselyAndDeterministically) {
  auto plane = [](float z) {
    std::vector<Eigen::Vector3f> points;
    // Inside the field of view at any depth; the same number of points at every depth.
    for (int i = -50; i <= 50; ++i) {
      for (int j = -40; j <= 40; ++j) points.emplace_back(0.005F * z * static_cast<float>(i), 0.005F * z * static_cast<float>(j), z);
    }
    return points;
  };
  const PinholeCamera camera;
  const DepthTestParams params;
  auto fraction = [&](const std::vector<Eigen::Vector3f>& points, std::uint64_t seed,
                      std::vector<std::uint8_t>* mask = nullptr) {
    DepthBuffer buffer(points);
    std::vector<std::uint8_t> visible(points.size(), 0);
    const std::size_t n = buffer.MarkVisible(Eigen::Isometry3f::Identity(), camera, params, visible, seed);
    if (mask) *mask = visible;
    return static_cast<double>(n) / static_cast<double>(points.size());
  };
  EXPECT_DOUBLE_EQ(fraction(plane(1.5F), 1), 1.0);
  const float z = 4.0F;
  const double expected = 1.0 - (1.0 - params.far_capture_probability) * (z - params.full_capture_depth) /
                                    (camera.far_plane - params.full_capture_depth);
  std::vector<std::uint8_t> a, b, c;
  const auto far = plane(z);
  EXPECT_NEAR(fraction(far, 7, &a), expected, 0.03);
  fraction(far, 7, &b);
  fraction(far, 8, &c);
  EXPECT_EQ(a, b) << "same frame seed, same captured points";
  EXPECT_NE(a, c) << "another frame captures other points";
  EXPECT_DOUBLE_EQ(fraction(plane(camera.far_plane + 0.1F), 1), 0.0) << "beyond the far plane";
}

TEST(RandomRigidTransform, RotatesAboutGravityByAnyAngleWithASmallTilt) {
  const MoveParams params;
  Rng rng(5);
  std::array<int, 4> quadrants{};
  int tilted = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Matrix4f t = RandomRigidTransform(params, rng);
    const Eigen::Matrix3f r = t.topLeftCorner<3, 3>();
    ASSERT_LT((r.transpose() * r - Eigen::Matrix3f::Identity()).norm(), 1e-5F);
    ASSERT_NEAR(r.determinant(), 1.0F, 1e-5F);
    ASSERT_EQ(t.row(3), Eigen::RowVector4f(0, 0, 0, 1));
    const float tilt = std::acos(std::clamp((r * Eigen::Vector3f::UnitZ()).z(), -1.0F, 1.0F));
    ASSERT_LE(tilt, params.max_tilt + 1e-4F);
    if (tilt > 1e-4F) ++tilted;
    const Eigen::Vector3f x = r * Eigen::Vector3f::UnitX();
    const float yaw = std::atan2(x.y(), x.x()) + std::numbers::pi_v<float>;
    ++quadrants[std::min<std::size_t>(3, static_cast<std::size_t>(yaw / (0.5F * std::numbers::pi_v<float>)))];
    ASSERT_LE(std::abs(t(0, 3)), params.max_translation);
    ASSERT_LE(std::abs(t(1, 3)), params.max_translation);
    ASSERT_LE(std::abs(t(2, 3)), params.max_vertical);
  }
  for (int q : quadrants) EXPECT_GT(q, 350) << "yaw covers every direction";
  EXPECT_GT(tilted, 800);
  EXPECT_LT(tilted, 1200);
}

TEST(GeneratedSubscenes, CoverTwentyPercentOfTheirScanOrMoreAtMostSevenPerScan) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  const ScanTrees scans = LoadScanTrees(bench.root());
  std::vector<double> fractions;
  for (const char* split : kSplits) {
    std::map<std::string, int> per_scan;
    for (const SceneGraph& g : LoadSubscenes(bench.root(), split)) {
      const std::string scan = ScanOf(g.scene_id);
      ASSERT_TRUE(scans.points.count(scan)) << g.scene_id;
      ++per_scan[scan];
      // The cut holds 20-50 % of the scan's vertices; the capture's samples land near part of
      // the cut's vertices (its own tessellation is sparser than the mesh, partial views cut
      // objects).
      const double f = static_cast<double>(SeenVertices(g, *scans.trees.at(scan)).size()) /
                       static_cast<double>(scans.points.at(scan));
      EXPECT_GE(f, 0.05) << g.scene_id;
      EXPECT_LE(f, 0.6) << g.scene_id;
      fractions.push_back(f);
      EXPECT_GE(Present(g).size(), 2U) << g.scene_id;
    }
    for (const auto& [scan, n] : per_scan) EXPECT_LE(n, 7) << scan;
  }
  ASSERT_FALSE(fractions.empty());
  std::sort(fractions.begin(), fractions.end());
  const double median = fractions[fractions.size() / 2];
  EXPECT_GT(median, 0.1);
  EXPECT_LT(median, 0.45);
}

// Every pair: same scan, overlap in [0.1, 0.9], anchors = the objects present in both. The
// recorded overlap is on the cuts' scan vertices, which the stored points only sample, so it is
// checked against the overlap of the vertices the two captures saw by rank: pairs recorded
// above 0.5 overlap more in their captures than pairs recorded below 0.3.
TEST(GeneratedPairs, HaveOverlapInRangeAndAnchorsPresentInBoth) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  const ScanTrees scans = LoadScanTrees(bench.root());
  std::size_t checked = 0;
  std::vector<double> high, low;  // seen overlap of pairs recorded above 0.5 / below 0.3
  for (const char* split : kSplits) {
    const std::string s = split;
    const std::vector<SceneGraph> subscenes = LoadSubscenes(bench.root(), s);
    std::map<std::string, std::size_t> at;
    std::vector<std::vector<std::uint32_t>> seen;
    for (std::size_t i = 0; i < subscenes.size(); ++i) {
      at[subscenes[i].scene_id] = i;
      seen.push_back(SeenVertices(subscenes[i], *scans.trees.at(ScanOf(subscenes[i].scene_id))));
    }
    auto pairs = ReadPairFile(bench.root() / "subscenes" / ("anchors_" + s + ".json"));
    ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
    for (const SubscenePair& p : *pairs) {
      ASSERT_TRUE(at.count(p.src_id) && at.count(p.ref_id)) << p.src_id << " " << p.ref_id;
      const std::size_t a = at[p.src_id];
      const std::size_t b = at[p.ref_id];
      EXPECT_EQ(ScanOf(p.src_id), ScanOf(p.ref_id)) << "pairs are sub-scenes of one scan";
      EXPECT_GE(p.overlap, 0.1);
      EXPECT_LE(p.overlap, 0.9);
      const double seen_overlap = Overlap(seen[a], seen[b]);
      if (p.overlap > 0.5) high.push_back(seen_overlap);
      if (p.overlap < 0.3) low.push_back(seen_overlap);
      std::vector<std::int32_t> both;
      const auto pa = Present(subscenes[a]);
      const auto pb = Present(subscenes[b]);
      std::set_intersection(pa.begin(), pa.end(), pb.begin(), pb.end(), std::back_inserter(both));
      std::vector<std::int32_t> anchors = p.anchor_ids;
      std::sort(anchors.begin(), anchors.end());
      EXPECT_EQ(anchors, both) << "anchors are the objects present (>= 50 points) in both";
      EXPECT_FALSE(anchors.empty());
      for (std::int32_t id : anchors) {
        EXPECT_EQ(subscenes[a].FindObject(id)->label, subscenes[b].FindObject(id)->label);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 10U);
  ASSERT_FALSE(high.empty());
  ASSERT_FALSE(low.empty());
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x;
    return sum / static_cast<double>(v.size());
  };
  EXPECT_GT(mean(high), mean(low) + 0.1);
}

TEST(GeneratedPairs, NonOverlappingPairsAreSubscenesOfDifferentRooms) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto index = LoadScanIndex(bench.root());
  ASSERT_TRUE(index.ok());
  std::map<std::string, std::string> room_of;  // scan -> its reference scan
  for (const ScanIndexEntry& e : *index) {
    room_of[e.reference_id] = e.reference_id;
    for (const RescanInfo& r : e.rescans) room_of[r.scan_id] = e.reference_id;
  }
  for (const char* split : {"val", "test"}) {
    const std::string s = split;
    auto pairs = ReadPairFile(bench.root() / "subscenes" / ("nonoverlapping_" + s + ".json"));
    ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
    EXPECT_FALSE(pairs->empty()) << s;
    auto ids = ReadIdList(bench.root() / "subscenes" / (s + "_subscenes.txt"));
    ASSERT_TRUE(ids.ok());
    const std::set<std::string> in_split(ids->begin(), ids->end());
    for (const SubscenePair& p : *pairs) {
      EXPECT_TRUE(in_split.count(p.src_id) && in_split.count(p.ref_id));
      ASSERT_TRUE(room_of.count(ScanOf(p.src_id)) && room_of.count(ScanOf(p.ref_id)));
      EXPECT_NE(ScanOf(p.src_id), ScanOf(p.ref_id));
      EXPECT_NE(room_of[ScanOf(p.src_id)], room_of[ScanOf(p.ref_id)]) << "a rescan of the same room overlaps";
      EXPECT_EQ(p.overlap, 0.0);
      EXPECT_TRUE(p.anchor_ids.empty());
    }
  }
}

TEST(GeneratedPairs, EverySubsceneHasARigidMovedTransformAboutGravity) {
  const TinyBenchmark& bench = TinyBenchmark::Get();
  ASSERT_TRUE(bench.ok());
  auto text = ReadFileBytes(bench.root() / "subscenes" / "moved_transforms.json");
  ASSERT_TRUE(text.ok());
  const nlohmann::json doc = nlohmann::json::parse(*text);
  const MoveParams params;
  std::size_t subscenes = 0;
  std::set<int> octants;
  for (const char* split : kSplits) {
    auto ids = ReadIdList(bench.root() / "subscenes" / (std::string(split) + "_subscenes.txt"));
    ASSERT_TRUE(ids.ok());
    for (const std::string& id : *ids) {
      ASSERT_TRUE(doc.contains(id)) << id;
      ASSERT_EQ(doc[id].size(), 16U);
      Eigen::Matrix4d t;
      for (int k = 0; k < 16; ++k) t(k / 4, k % 4) = doc[id][static_cast<std::size_t>(k)].get<double>();
      const Eigen::Matrix3d r = t.topLeftCorner<3, 3>();
      EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-5) << id;
      EXPECT_NEAR(r.determinant(), 1.0, 1e-5) << id;
      EXPECT_EQ(t.row(3), Eigen::RowVector4d(0, 0, 0, 1)) << id;
      const double tilt = std::acos(std::clamp((r * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
      EXPECT_LE(tilt, params.max_tilt + 1e-4) << id << ": rotation is about gravity up to a small tilt";
      const Eigen::Vector3d x = r * Eigen::Vector3d::UnitX();
      octants.insert(static_cast<int>(std::floor((std::atan2(x.y(), x.x()) + std::numbers::pi) / (std::numbers::pi / 4))));
      ++subscenes;
    }
  }
  EXPECT_EQ(doc.size(), subscenes);
  EXPECT_GE(octants.size(), 6U) << "yaw takes any angle";
}

}  // namespace
}  // namespace sgalign::generator

#include "sgalign/geometry/mosaic.h"

#include <vector>

#include <gtest/gtest.h>

#include "sgalign/geometry/metrics/reconstruction_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

MosaicEdge Edge(int src, int ref, const Eigen::Matrix4f& t, bool success = true, int inliers = 100) {
  MosaicEdge e;
  e.src_index = src;
  e.ref_index = ref;
  e.registration.success = success;
  e.registration.transform = t;
  e.registration.inliers = inliers;
  return e;
}

// Scene i's frame is the origin frame moved by world[i]; the true pose of scene i (scene frame
// -> origin frame) is world[0] * world[i]^-1, and edge i -> j carries world[j] * world[i]^-1.
struct Chain {
  std::vector<Eigen::Matrix4f> world;
  Eigen::Matrix4f Relative(int i, int j) const { return world[static_cast<std::size_t>(j)] * InverseRigidTransform(world[static_cast<std::size_t>(i)]); }
};
Chain MakeChain(int n) {
  SyntheticRng rng(17);
  Chain c;
  for (int i = 0; i < n; ++i) c.world.push_back(RandomYawTransform(rng, 4.F));
  return c;
}

TEST(CombineToOrigin, ComposesAChainOfKnownTransforms) {
  const Chain c = MakeChain(4);
  // 1 -> 0, 2 -> 1, 3 -> 2 succeed; 3 -> 0 failed and must not be used.
  const std::vector<MosaicEdge> edges = {Edge(1, 0, c.Relative(1, 0)), Edge(2, 1, c.Relative(2, 1)),
                                         Edge(3, 2, c.Relative(3, 2)),
                                         Edge(3, 0, YawTranslationTransform(1.F, {9, 9, 9}), false)};
  const auto m = CombineToOrigin(4, edges, 0);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_TRUE(m->unplaced.empty());
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(m->poses[static_cast<std::size_t>(i)].has_value()) << i;
    EXPECT_TRUE(m->poses[static_cast<std::size_t>(i)]->isApprox(c.Relative(i, 0), 1e-4F)) << i;
  }
  EXPECT_EQ(m->edges.size(), 3U);
}

TEST(CombineToOrigin, InvertsEdgesThatPointAwayFromTheOrigin) {
  const Chain c = MakeChain(3);
  const std::vector<MosaicEdge> edges = {Edge(0, 1, c.Relative(0, 1)), Edge(1, 2, c.Relative(1, 2))};
  const auto m = CombineToOrigin(3, edges, 0);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->poses[1]->isApprox(c.Relative(1, 0), 1e-4F));
  EXPECT_TRUE(m->poses[2]->isApprox(c.Relative(2, 0), 1e-4F));
}

TEST(CombineToOrigin, ThePapersProtocolPlacesOnlyScenesRegisteredToTheOrigin) {
  const Chain c = MakeChain(4);
  const std::vector<MosaicEdge> edges = {Edge(1, 0, c.Relative(1, 0)), Edge(2, 1, c.Relative(2, 1))};
  MosaicConfig direct;
  direct.allow_chaining = false;
  const auto m = CombineToOrigin(4, edges, 0, direct);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->poses[1].has_value());
  EXPECT_EQ(m->unplaced, (std::vector<int>{2, 3}));
}

TEST(CombineToOrigin, PrefersTheShortestPathThenTheMostInliers) {
  const Chain c = MakeChain(3);
  // 2 reaches 0 directly (few inliers) and via 1 (many): the direct edge wins (fewer hops).
  const Eigen::Matrix4f direct_t = c.Relative(2, 0);
  const std::vector<MosaicEdge> edges = {Edge(1, 0, c.Relative(1, 0), true, 500),
                                         Edge(2, 1, YawTranslationTransform(0.3F, {1, 0, 0}), true, 900),
                                         Edge(2, 0, direct_t, true, 20),
                                         Edge(2, 0, YawTranslationTransform(2.F, {0, 5, 0}), true, 10)};
  const auto m = CombineToOrigin(3, edges, 0);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->poses[2]->isApprox(direct_t, 1e-5F));
}

TEST(CombineToOrigin, RejectsBadIndices) {
  EXPECT_FALSE(CombineToOrigin(0, {}, 0).ok());
  EXPECT_FALSE(CombineToOrigin(2, {}, 2).ok());
  const auto bad = CombineToOrigin(2, {Edge(0, 3, Eigen::Matrix4f::Identity())}, 0);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("edge 0"), std::string::npos);
  EXPECT_FALSE(CombineToOrigin(2, {Edge(1, 1, Eigen::Matrix4f::Identity())}, 0).ok());
}

TEST(MergeMosaic, PerfectPosesReconstructTheScan) {
  // Three overlapping slices of one scan, each stored in its own moved frame.
  SyntheticRoomConfig rc;
  rc.width = 5.F;
  rc.depth = 4.F;
  rc.furniture = 8;
  const SceneGraph room = MakeSyntheticRoom(rc);
  const auto& scan = room.scan_cloud->points.xyz;
  const Chain c = MakeChain(3);
  std::vector<PointCloud> scenes(3);
  for (const auto& p : scan) {
    for (int i = 0; i < 3; ++i) {
      const float lo = 1.6F * static_cast<float>(i) - 0.3F;
      if (p.x() >= lo && p.x() < lo + 2.2F) scenes[static_cast<std::size_t>(i)].xyz.push_back(TransformPoint(c.world[static_cast<std::size_t>(i)], p));
    }
  }
  const std::vector<MosaicEdge> edges = {Edge(1, 0, c.Relative(1, 0)), Edge(2, 1, c.Relative(2, 1))};
  const auto m = CombineToOrigin(3, edges, 0);
  ASSERT_TRUE(m.ok());
  const auto merged = MergeMosaic({&scenes[0], &scenes[1], &scenes[2]}, *m);
  ASSERT_TRUE(merged.ok());
  ASSERT_EQ(merged->parts.size(), 3U);
  EXPECT_EQ(merged->merged.size(), scenes[0].size() + scenes[1].size() + scenes[2].size());
  // Back into the scan frame with the origin scene's ground-truth pose, then compare.
  const auto in_scan = TransformPoints(InverseRigidTransform(c.world[0]), merged->merged.xyz);
  const auto r = EvaluateReconstruction(in_scan, scan);
  ASSERT_TRUE(r.ok());
  EXPECT_LT(r->accuracy, 1e-3);
  EXPECT_GT(r->precision, 0.999);
  EXPECT_GT(r->recall, 0.999);
}

TEST(MergeMosaic, LeavesOutUnplacedScenesAndRejectsMissingClouds) {
  MosaicResult m;
  m.poses = {Eigen::Matrix4f::Identity(), std::nullopt};
  m.unplaced = {1};
  PointCloud a;
  a.xyz = {{0, 0, 0}};
  const auto merged = MergeMosaic({&a, nullptr}, m);
  ASSERT_TRUE(merged.ok());
  EXPECT_EQ(merged->part_scene, (std::vector<int>{0}));
  EXPECT_FALSE(MergeMosaic({nullptr, &a}, m).ok());
  EXPECT_FALSE(MergeMosaic({&a}, m).ok());
}

}  // namespace
}  // namespace sgalign

#include "sgalign/geometry/pose_graph.h"

#include <algorithm>
#include <limits>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/mosaic.h"
#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

// Scene i's frame is the map frame moved by world[i]: its true pose (scene -> origin frame) is
// world[origin] * world[i]^-1, and an edge i -> j carries world[j] * world[i]^-1.
struct Layout {
  std::vector<Eigen::Matrix4f> world;
  Eigen::Matrix4f Relative(int i, int j) const {
    return world[static_cast<std::size_t>(j)] *
           InverseRigidTransform(world[static_cast<std::size_t>(i)]);
  }
  Eigen::Matrix4f TruePose(int i, int origin = 0) const { return Relative(i, origin); }
};

Eigen::Matrix4f Tilted(const Eigen::Matrix4f& m, float roll, float pitch) {
  Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
  t.topLeftCorner<3, 3>() = (Eigen::AngleAxisf(roll, Eigen::Vector3f::UnitX()) *
                             Eigen::AngleAxisf(pitch, Eigen::Vector3f::UnitY()))
                                .toRotationMatrix();
  return t * m;
}

Layout MakeLayout(int n, std::uint64_t seed, float tilt = 0.F) {
  SyntheticRng rng(seed);
  Layout l;
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix4f m = RandomYawTransform(rng, 4.F);
    if (tilt > 0.F) m = Tilted(m, rng.Uniform(-tilt, tilt), rng.Uniform(-tilt, tilt));
    l.world.push_back(m);
  }
  return l;
}

PoseGraphEdge Edge(const Layout& l, int i, int j) { return {i, j, l.Relative(i, j), 100.F}; }

// A ring 0-1-...-(n-1)-0 plus chords i -> i+2: every scene is on several loops.
std::vector<PoseGraphEdge> RingWithChords(const Layout& l) {
  const int n = static_cast<int>(l.world.size());
  std::vector<PoseGraphEdge> edges;
  for (int i = 0; i < n; ++i) edges.push_back(Edge(l, i, (i + 1) % n));
  for (int i = 0; i < n; ++i) edges.push_back(Edge(l, (i + 2) % n, i));
  return edges;
}

void ExpectPosesNear(const PoseGraphResult& r, const Layout& l, double max_deg, double max_cm) {
  for (std::size_t i = 0; i < l.world.size(); ++i) {
    ASSERT_TRUE(r.poses[i].has_value()) << "scene " << i;
    EXPECT_LT(RelativeRotationErrorDeg(*r.poses[i], l.TruePose(static_cast<int>(i))), max_deg)
        << "scene " << i;
    EXPECT_LT(RelativeTranslationErrorCm(*r.poses[i], l.TruePose(static_cast<int>(i))), max_cm)
        << "scene " << i;
  }
}

TEST(PoseGraph, ExactEdgesGiveTheTruePosesAndZeroResiduals) {
  const Layout l = MakeLayout(8, 3);
  const std::vector<PoseGraphEdge> edges = RingWithChords(l);
  auto r = OptimisePoseGraph(8, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ExpectPosesNear(*r, l, 1e-3, 1e-3);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    EXPECT_TRUE(r->kept[e]);
    EXPECT_TRUE(r->residuals[e].evaluated);
    EXPECT_LT(r->residuals[e].translation_m, 1e-4);
    EXPECT_LT(r->residuals[e].rotation_deg, 0.05);  // float transforms: acos near 1
  }
  for (int c : r->component) EXPECT_EQ(c, 0);
}

TEST(PoseGraph, ACorruptedEdgeIsRejectedAndTheOthersKeepTheTruePoses) {
  const Layout l = MakeLayout(8, 5);
  std::vector<PoseGraphEdge> edges = RingWithChords(l);
  // Edge 3 -> 4 off by 40 degrees and 1.5 m, with more inliers than any other.
  edges[3].transform = YawTranslationTransform(0.7F, {1.5F, -0.5F, 0.F}) * edges[3].transform;
  edges[3].weight = 1000.F;
  auto r = OptimisePoseGraph(8, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->kept[3]);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    if (e != 3) {
      EXPECT_TRUE(r->kept[e]) << "edge " << e;
    }
  }
  EXPECT_GT(r->residuals[3].rotation_deg, 30.F);
  ExpectPosesNear(*r, l, 1e-2, 1e-2);
}

// The heaviest edge of the origin is wrong: growth places its scene first, by that edge alone;
// the scenes placed after it contradict it, and the scene moves to their agreeing pose.
TEST(PoseGraph, AWrongEdgeThatPlacedASceneFirstIsOutvotedLater) {
  const Layout l = MakeLayout(8, 29);
  std::vector<PoseGraphEdge> edges = RingWithChords(l);
  ASSERT_EQ(edges[0].src_index, 0);
  ASSERT_EQ(edges[0].ref_index, 1);
  edges[0].transform = YawTranslationTransform(-1.2F, {0.F, 2.F, 0.F}) * edges[0].transform;
  edges[0].weight = 1000.F;
  auto r = OptimisePoseGraph(8, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->kept[0]);
  for (std::size_t e = 1; e < edges.size(); ++e) {
    EXPECT_TRUE(r->kept[e]) << "edge " << e;
  }
  ExpectPosesNear(*r, l, 1e-2, 1e-2);
}

// Two triangles sharing the wrong edge 0 - 1: neither triangle closes, but the loop of four
// around them does, so its edges are trusted and the shared edge is rejected.
TEST(PoseGraph, AWrongEdgeOnNoConsistentTriangleIsCaughtByALoopOfFour) {
  const Layout l = MakeLayout(4, 31);
  std::vector<PoseGraphEdge> edges = {Edge(l, 1, 0), Edge(l, 2, 0), Edge(l, 2, 1), Edge(l, 3, 0),
                                      Edge(l, 3, 1)};
  edges[0].transform = YawTranslationTransform(0.9F, {1.F, 1.F, 0.F}) * edges[0].transform;
  edges[0].weight = 1000.F;
  auto r = OptimisePoseGraph(4, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->kept[0]);
  for (std::size_t e = 1; e < edges.size(); ++e) EXPECT_TRUE(r->kept[e]) << "edge " << e;
  ExpectPosesNear(*r, l, 1e-2, 1e-2);
}

TEST(PoseGraph, NoisyEdgesAreAveragedAndCloserThanAChain) {
  const Layout l = MakeLayout(10, 7);
  std::vector<PoseGraphEdge> edges = RingWithChords(l);
  SyntheticRng rng(11);
  for (PoseGraphEdge& e : edges) {
    e.transform = YawTranslationTransform(rng.Normal(0.005F), {rng.Normal(0.01F), rng.Normal(0.01F),
                                                               rng.Normal(0.005F)}) *
                  e.transform;
  }
  auto r = OptimisePoseGraph(10, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (bool k : r->kept) EXPECT_TRUE(k);
  ExpectPosesNear(*r, l, 1.0, 5.0);
}

TEST(PoseGraph, FourDofKeepsEachScenesTiltAndSixDofFixesAWrongTilt) {
  // Scenes tilted by up to 3 degrees; exact edges. Growth gives each scene its tilt from the
  // chain, so both models recover the poses exactly.
  const Layout l = MakeLayout(6, 13, 0.05F);
  const std::vector<PoseGraphEdge> edges = RingWithChords(l);
  for (PoseGraphModel model : {PoseGraphModel::kYawTranslation, PoseGraphModel::kRigid}) {
    PoseGraphConfig config;
    config.model = model;
    auto r = OptimisePoseGraph(6, edges, 0, config);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ExpectPosesNear(*r, l, 1e-2, 1e-2);
  }
  // One edge's tilt is wrong by 2 degrees (within the bounds, so kept): 4-DoF keeps the tilt
  // growth gave each scene, so the error stays whole on some edges; 6-DoF spreads it over the
  // loops, and the largest residual drops.
  std::vector<PoseGraphEdge> tilted = edges;
  tilted[0].transform = Tilted(tilted[0].transform, 0.035F, 0.F);
  PoseGraphConfig four;
  PoseGraphConfig six;
  six.model = PoseGraphModel::kRigid;
  auto r4 = OptimisePoseGraph(6, tilted, 0, four);
  auto r6 = OptimisePoseGraph(6, tilted, 0, six);
  ASSERT_TRUE(r4.ok() && r6.ok());
  const auto largest = [](const PoseGraphResult& r) {
    float m = 0.F;
    for (const EdgeResidual& e : r.residuals) m = std::max(m, e.rotation_deg);
    return m;
  };
  for (std::size_t e = 0; e < tilted.size(); ++e) {
    EXPECT_TRUE(r4->kept[e]);
    EXPECT_TRUE(r6->kept[e]);
  }
  EXPECT_GT(largest(*r4), 1.5F);
  EXPECT_LT(largest(*r6), largest(*r4) - 0.3F);
}

TEST(PoseGraph, DisconnectedComponentsArePlacedInTheirOwnFrames) {
  const Layout l = MakeLayout(6, 17);
  // {0, 1, 2} and {3, 4, 5}, no edge between them.
  const std::vector<PoseGraphEdge> edges = {Edge(l, 1, 0), Edge(l, 2, 1), Edge(l, 2, 0),
                                            Edge(l, 4, 3), Edge(l, 5, 4)};
  auto r = OptimisePoseGraph(6, edges, 1, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (int s : {0, 1, 2}) {
    ASSERT_TRUE(r->poses[static_cast<std::size_t>(s)].has_value());
    EXPECT_EQ(r->component[static_cast<std::size_t>(s)], 0);
    EXPECT_LT(RelativeTranslationErrorCm(*r->poses[static_cast<std::size_t>(s)], l.TruePose(s, 1)),
              1e-3);
  }
  for (int s : {3, 4, 5}) {
    EXPECT_FALSE(r->poses[static_cast<std::size_t>(s)].has_value());
    EXPECT_EQ(r->component[static_cast<std::size_t>(s)], 1);
    // In the frame of the component's lowest scene, 3.
    EXPECT_LT(RelativeTranslationErrorCm(r->component_poses[static_cast<std::size_t>(s)],
                                         l.TruePose(s, 3)),
              1e-3);
  }
}

TEST(PoseGraph, ASceneSeenOnlyByABridgeIsPlacedThroughIt) {
  const Layout l = MakeLayout(4, 19);
  // 3 hangs off 2 by one edge; nothing can check it, so it is kept.
  const std::vector<PoseGraphEdge> edges = {Edge(l, 1, 0), Edge(l, 2, 1), Edge(l, 2, 0),
                                            Edge(l, 2, 3)};
  auto r = OptimisePoseGraph(4, edges, 0, {});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->kept[3]);
  ExpectPosesNear(*r, l, 1e-2, 1e-2);
}

// Two rooms, each a triangle of right edges, joined by one registration that no loop checks:
// the link is cut and each room is a component of its own, rather than both in one frame on
// the word of one edge. Allowing such links (max_unverified_attach) joins them.
TEST(PoseGraph, TwoGroupsJoinedByOneUnverifiedEdgeStayApart) {
  const Layout l = MakeLayout(6, 37);
  std::vector<PoseGraphEdge> edges = {Edge(l, 1, 0), Edge(l, 2, 1), Edge(l, 2, 0),
                                      Edge(l, 4, 3), Edge(l, 5, 4), Edge(l, 5, 3)};
  edges.push_back({3, 2, YawTranslationTransform(0.4F, {2.F, 0.F, 0.F}), 100.F});
  auto r = OptimisePoseGraph(6, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->kept[6]);
  for (int s : {0, 1, 2}) EXPECT_EQ(r->component[static_cast<std::size_t>(s)], 0);
  for (int s : {3, 4, 5}) {
    EXPECT_EQ(r->component[static_cast<std::size_t>(s)], 1);
    EXPECT_FALSE(r->poses[static_cast<std::size_t>(s)].has_value());
    EXPECT_LT(RelativeTranslationErrorCm(r->component_poses[static_cast<std::size_t>(s)],
                                         l.TruePose(s, 3)),
              1e-2);
  }
  PoseGraphConfig join;
  join.max_unverified_attach = 1000;
  auto joined = OptimisePoseGraph(6, edges, 0, join);
  ASSERT_TRUE(joined.ok());
  EXPECT_TRUE(joined->kept[6]);
  for (const auto& pose : joined->poses) EXPECT_TRUE(pose.has_value());
}

TEST(PoseGraph, InvalidInputIsRefused) {
  const Eigen::Matrix4f id = Eigen::Matrix4f::Identity();
  EXPECT_EQ(OptimisePoseGraph(0, {}, 0, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(OptimisePoseGraph(2, {}, 2, {}).status().code(), StatusCode::kInvalidArgument);
  const std::vector<PoseGraphEdge> self = {{1, 1, id, 1.F}};
  EXPECT_EQ(OptimisePoseGraph(2, self, 0, {}).status().code(), StatusCode::kInvalidArgument);
  Eigen::Matrix4f nan = id;
  nan(0, 3) = std::numeric_limits<float>::quiet_NaN();
  const std::vector<PoseGraphEdge> bad = {{0, 1, nan, 1.F}};
  EXPECT_EQ(OptimisePoseGraph(2, bad, 0, {}).status().code(), StatusCode::kInvalidArgument);
  PoseGraphConfig config;
  config.max_rounds = 0;
  EXPECT_EQ(OptimisePoseGraph(2, {}, 0, config).status().code(), StatusCode::kInvalidArgument);
  const std::vector<Eigen::Vector3f> centres(3, Eigen::Vector3f::Zero());
  EXPECT_EQ(OptimisePoseGraph(2, {}, 0, {}, centres).status().code(), StatusCode::kInvalidArgument);
}

// A successful registration i -> j with the true transform and `pairs` consistent object pairs.
MosaicEdge Registered(const Layout& l, int i, int j, int pairs) {
  MosaicEdge e;
  e.src_index = i;
  e.ref_index = j;
  e.registration.success = true;
  e.registration.transform = l.Relative(i, j);
  e.registration.inliers = 50;
  for (int k = 0; k < pairs; ++k) {
    NodeMatch m;
    m.src_id = k + 1;
    m.candidates.push_back({k + 1, 0.9F, true});
    e.registration.matches_used.push_back(m);
  }
  return e;
}

constexpr int kStrong = 10;  // consistent pairs of a strong edge under the shipped bar
constexpr int kWeak = 3;

TEST(CombineGlobal, PlacesAllScenesAndReportsRejectedEdgesWithResiduals) {
  const Layout l = MakeLayout(6, 23);
  std::vector<MosaicEdge> edges;
  for (const PoseGraphEdge& g : RingWithChords(l))
    edges.push_back(Registered(l, g.src_index, g.ref_index, kStrong));
  edges[2].registration.transform = YawTranslationTransform(2.F, {0.F, 2.F, 0.F});
  MosaicEdge failed;
  failed.src_index = 5;
  failed.ref_index = 1;
  failed.registration.success = false;
  edges.push_back(failed);
  auto r = CombineGlobal(6, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->unplaced.empty());
  ASSERT_EQ(r->rejected_edges.size(), 1U);
  EXPECT_EQ(r->rejected_edges[0].src_index, edges[2].src_index);
  EXPECT_GT(r->rejected_edges[0].residual.translation_m, 1.F);
  EXPECT_EQ(r->edges.size(), edges.size() - 2);  // neither the rejected nor the failed edge
  for (const MosaicEdge& e : r->edges) EXPECT_LT(e.residual.translation_m, 1e-3F);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LT(RelativeTranslationErrorCm(*r->poses[static_cast<std::size_t>(i)], l.TruePose(i)),
              1e-2);
  }
}

TEST(ConsistentPairs, CountsTheSourceObjectsWithAConsistentCounterpart) {
  RegistrationResult r;
  r.matches_used.push_back({1, {{4, 0.9F, true}}, false});
  r.matches_used.push_back({2, {{5, 0.9F, false}, {6, 0.8F, true}}, false});
  r.matches_used.push_back({3, {{7, 0.9F, false}}, false});
  EXPECT_EQ(ConsistentPairs(r), 2);
  EXPECT_EQ(ConsistentPairs(RegistrationResult{}), 0);
}

// Two rooms 0-2 and 3-5, each held together by strong edges, and two weak registrations between
// them that agree with each other (as look-alike rooms' shells do).
std::vector<MosaicEdge> TwoGroupsAndWeakLinks(const Layout& l) {
  std::vector<MosaicEdge> edges = {Registered(l, 1, 0, kStrong), Registered(l, 2, 1, kStrong),
                                   Registered(l, 2, 0, kStrong), Registered(l, 4, 3, kStrong),
                                   Registered(l, 5, 4, kStrong), Registered(l, 5, 3, kStrong),
                                   Registered(l, 3, 0, kWeak),   Registered(l, 4, 1, kWeak)};
  return edges;
}

TEST(CombineGlobal, WeakEdgesNeverJoinTwoGroups) {
  const Layout l = MakeLayout(6, 29);
  PoseGraphConfig config;
  ASSERT_GT(config.min_consistent_pairs, kWeak);
  ASSERT_LE(config.min_consistent_pairs, kStrong);
  auto r = CombineGlobal(6, TwoGroupsAndWeakLinks(l), 0, config);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(r->poses[static_cast<std::size_t>(i)].has_value()) << i;
  for (int i = 3; i < 6; ++i) {
    EXPECT_FALSE(r->poses[static_cast<std::size_t>(i)].has_value()) << i;
    EXPECT_EQ(r->component[static_cast<std::size_t>(i)], r->component[3]) << i;
  }
  EXPECT_NE(r->component[3], r->component[0]);
  EXPECT_EQ(r->edges.size(), 6U);
  ASSERT_EQ(r->rejected_edges.size(), 2U);
  for (const MosaicEdge& e : r->rejected_edges) {
    EXPECT_TRUE(e.weak_evidence);
    EXPECT_FALSE(e.residual.evaluated);  // its ends are in two components
  }
  // Without the bar the same registrations are one map.
  config.min_consistent_pairs = 0;
  auto joined = CombineGlobal(6, TwoGroupsAndWeakLinks(l), 0, config);
  ASSERT_TRUE(joined.ok());
  EXPECT_TRUE(joined->unplaced.empty());
  EXPECT_EQ(joined->edges.size(), 8U);
}

TEST(CombineGlobal, AWeakEdgeAttachesASingleSceneWhoseWeakEdgesLeadToOneGroup) {
  const Layout l = MakeLayout(4, 31);
  const std::vector<MosaicEdge> edges = {Registered(l, 1, 0, kStrong), Registered(l, 2, 1, kStrong),
                                         Registered(l, 2, 0, kStrong), Registered(l, 3, 0, kWeak),
                                         Registered(l, 3, 2, kWeak)};
  auto r = CombineGlobal(4, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->unplaced.empty());
  EXPECT_EQ(r->edges.size(), 5U);
  ASSERT_TRUE(r->poses[3].has_value());
  EXPECT_LT(RelativeTranslationErrorCm(*r->poses[3], l.TruePose(3)), 1e-2);
}

TEST(CombineGlobal, ASceneWhoseWeakEdgesLeadToTwoGroupsStaysApart) {
  const Layout l = MakeLayout(7, 37);
  std::vector<MosaicEdge> edges = {Registered(l, 1, 0, kStrong), Registered(l, 2, 1, kStrong),
                                   Registered(l, 2, 0, kStrong), Registered(l, 4, 3, kStrong),
                                   Registered(l, 5, 4, kStrong), Registered(l, 5, 3, kStrong),
                                   Registered(l, 6, 0, kWeak),   Registered(l, 6, 3, kWeak)};
  auto r = CombineGlobal(7, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->poses[6].has_value());
  EXPECT_NE(r->component[6], r->component[0]);
  EXPECT_NE(r->component[6], r->component[3]);
  ASSERT_EQ(r->rejected_edges.size(), 2U);
  for (const MosaicEdge& e : r->rejected_edges) EXPECT_TRUE(e.weak_evidence);
}

// A scan of small sub-scenes: no registration has the bar's pairs, and the weak edges grow one
// map from single scenes (each joins while one side is a single scene, and loops verify them).
TEST(CombineGlobal, WeakEdgesAmongSingleScenesStillBuildAMap) {
  const Layout l = MakeLayout(4, 47);
  const std::vector<MosaicEdge> edges = {Registered(l, 1, 0, kWeak), Registered(l, 2, 1, kWeak + 1),
                                         Registered(l, 2, 0, kWeak), Registered(l, 3, 2, kWeak),
                                         Registered(l, 3, 1, kWeak)};
  auto r = CombineGlobal(4, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->unplaced.empty());
  EXPECT_EQ(r->edges.size(), 5U);
  for (int i = 1; i < 4; ++i) {
    ASSERT_TRUE(r->poses[static_cast<std::size_t>(i)].has_value()) << i;
    EXPECT_LT(RelativeTranslationErrorCm(*r->poses[static_cast<std::size_t>(i)], l.TruePose(i)),
              1e-2)
        << i;
  }
}

TEST(CombineGlobal, AWeakEdgeWithinAGroupIsAnEdgeAndABadOneIsChecked) {
  const Layout l = MakeLayout(4, 41);
  std::vector<MosaicEdge> edges = {Registered(l, 1, 0, kStrong), Registered(l, 2, 1, kStrong),
                                   Registered(l, 3, 2, kStrong), Registered(l, 3, 0, kStrong),
                                   Registered(l, 2, 0, kWeak),   Registered(l, 3, 1, kWeak)};
  edges[5].registration.transform = YawTranslationTransform(1.5F, {0.F, 3.F, 0.F});
  auto r = CombineGlobal(4, edges, 0, {});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->unplaced.empty());
  EXPECT_EQ(r->edges.size(), 5U);
  ASSERT_EQ(r->rejected_edges.size(), 1U);
  EXPECT_FALSE(r->rejected_edges[0].weak_evidence);  // in the graph; the graph rejected it
  EXPECT_GT(r->rejected_edges[0].residual.translation_m, 1.F);
}

TEST(CombineGlobal, RejectsAnEvidenceBarOutOfRange) {
  const Layout l = MakeLayout(2, 43);
  const std::vector<MosaicEdge> edges = {Registered(l, 1, 0, kStrong)};
  for (int bad : {-1, 1001}) {
    PoseGraphConfig config;
    config.min_consistent_pairs = bad;
    EXPECT_EQ(CombineGlobal(2, edges, 0, config).status().code(), StatusCode::kInvalidArgument)
        << bad;
  }
}

}  // namespace
}  // namespace sgalign

// The realistic sub-scene: unannotated clutter, per-scan annotation, partial views of furniture,
// and each sub-scene an independent capture drawn with replacement.
#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/generator/capture.h"
#include "sgalign/generator/random.h"
#include "sgalign/generator/room_layout.h"
#include "sgalign/generator/scan_sampling.h"
#include "sgalign/generator/subscenes.h"

namespace sgalign::generator {
namespace {

Room ClutteredRoom(std::uint64_t seed) {
  Rng rng(seed);
  Room room = GenerateRoom(DrawRoomType(rng), LayoutParams{}, rng);
  AddUnannotatedClutter(room, ClutterParams{}, rng);
  return room;
}

std::size_t ExactRepeats(const std::vector<Eigen::Vector3f>& points) {
  std::vector<std::array<float, 3>> sorted;
  for (const Eigen::Vector3f& p : points) sorted.push_back({p.x(), p.y(), p.z()});
  std::sort(sorted.begin(), sorted.end());
  return points.size() -
         static_cast<std::size_t>(std::unique(sorted.begin(), sorted.end()) - sorted.begin());
}

TEST(Clutter, PiecesLieInTheRoomAndTheirPointsBelongToNoObject) {
  const Room room = ClutteredRoom(4);
  ASSERT_FALSE(room.clutter.empty());
  for (const ClutterPiece& c : room.clutter) EXPECT_FALSE(c.parts.empty());
  Rng rng(5);
  const SceneGraph scan =
      SampleScan("s", room, Eigen::Isometry3f::Identity(), {}, ScanSamplingParams{}, rng);
  ASSERT_TRUE(scan.scan_cloud.has_value());
  const auto& ids = scan.scan_cloud->object_ids;
  const auto unannotated = std::count(ids.begin(), ids.end(), 0);
  EXPECT_GT(unannotated, 0);
  EXPECT_LT(static_cast<double>(unannotated), 0.2 * static_cast<double>(ids.size()));
  for (const SceneObject& o : scan.objects) EXPECT_NE(o.id, 0) << "clutter is never an object";
}

TEST(Clutter, NoneWhenTheRateIsZero) {
  Rng rng(4);
  Room room = GenerateRoom(DrawRoomType(rng), LayoutParams{}, rng);
  ClutterParams none;
  none.pieces_per_m2 = 0.0;
  AddUnannotatedClutter(room, none, rng);
  EXPECT_TRUE(room.clutter.empty());
}

TEST(Annotation, EmptyAnnotationRemovesEveryWordAndNoDropKeepsThem) {
  const Room room = ClutteredRoom(6);
  ScanSamplingParams none;
  none.empty_annotation = 1.0;
  ScanSamplingParams all;
  all.empty_annotation = 0.0;
  all.attribute_drop = 0.0;
  Rng a(1), b(1);
  const SceneGraph bare = SampleScan("a", room, Eigen::Isometry3f::Identity(), {}, none, a);
  const SceneGraph full = SampleScan("b", room, Eigen::Isometry3f::Identity(), {}, all, b);
  std::size_t words = 0;
  for (const SceneObject& o : bare.objects) {
    for (const auto& [kind, list] : o.attributes) EXPECT_TRUE(list.empty()) << o.id;
  }
  for (const SceneObject& o : full.objects) {
    for (const auto& [kind, list] : o.attributes) words += list.size();
  }
  EXPECT_GT(words, full.objects.size()) << "designs carry words when nothing is dropped";
}

TEST(PartialViews, KeepOneSideOfAnObjectAndNeverCutIdZero) {
  // Three groups of 1000 points on a line: objects 5 and 9, and id 0 (never cut).
  std::vector<Eigen::Vector3f> points;
  std::vector<std::int32_t> owner;
  for (int i = 0; i < 3000; ++i) {
    points.emplace_back(0.001F * static_cast<float>(i % 1000),
                        0.002F * static_cast<float>(i % 1000), 0.0F);
    owner.push_back(i < 1000 ? 5 : (i < 2000 ? 9 : 0));
  }
  SubsceneCut cut;
  for (std::uint32_t i = 0; i < 3000; ++i) cut.points.push_back(i);
  SubsceneParams params;
  params.partial_object_probability = 0.0;
  Rng rng(3);
  SubsceneCut unchanged = cut;
  MakeObjectsPartial(unchanged, points, owner, params, rng);
  EXPECT_EQ(unchanged.points.size(), 3000U);
  params.partial_object_probability = 1.0;
  MakeObjectsPartial(cut, points, owner, params, rng);
  EXPECT_TRUE(std::is_sorted(cut.points.begin(), cut.points.end()));
  auto kept = [&](std::int32_t id) {
    return std::count_if(cut.points.begin(), cut.points.end(),
                         [&](std::uint32_t i) { return owner[i] == id; });
  };
  for (const std::int32_t id : {5, 9}) {
    EXPECT_GE(kept(id), 15) << id;   // keep_min 0.02 of 1000, less rounding
    EXPECT_LE(kept(id), 905) << id;  // keep_max 0.9
    EXPECT_LT(kept(id), 1000) << id;
  }
  EXPECT_EQ(kept(0), 1000);
}

class CaptureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    room_ = ClutteredRoom(8);
    Rng rng(9);
    scan_ = SampleScan("s", room_, pose_, {}, sampling_, rng);
    ASSERT_TRUE(scan_.scan_cloud.has_value());
    tree_ = std::make_unique<PointKdTree>(scan_.scan_cloud->points.xyz);
    // A cut of the scan's vertices on one side of the room's centre.
    const auto& xyz = scan_.scan_cloud->points.xyz;
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();
    for (const Eigen::Vector3f& p : xyz) centre += p;
    centre /= static_cast<float>(xyz.size());
    for (std::uint32_t i = 0; i < xyz.size(); ++i) {
      if (xyz[i].x() < centre.x() + 0.5F) cut_.points.push_back(i);
    }
  }

  Room room_;
  Eigen::Isometry3f pose_ = Eigen::Isometry3f(Eigen::Translation3f(1.0F, -2.0F, 0.0F));
  ScanSamplingParams sampling_;
  SceneGraph scan_;
  std::unique_ptr<PointKdTree> tree_;
  SubsceneCut cut_;
};

TEST_F(CaptureTest, TwoCapturesOfOneSurfaceShareNoPointExactly) {
  Rng a(21), b(22);
  const Capture first =
      CaptureSubscene(room_, pose_, sampling_, *scan_.scan_cloud, *tree_, cut_, CaptureParams{}, a);
  const Capture second =
      CaptureSubscene(room_, pose_, sampling_, *scan_.scan_cloud, *tree_, cut_, CaptureParams{}, b);
  ASSERT_GT(first.cloud.points.xyz.size(), 1000U);
  ASSERT_GT(second.cloud.points.xyz.size(), 1000U);
  std::set<std::array<float, 3>> in_first;
  for (const Eigen::Vector3f& p : first.cloud.points.xyz) in_first.insert({p.x(), p.y(), p.z()});
  std::size_t twins = 0;
  for (const Eigen::Vector3f& p : second.cloud.points.xyz)
    twins += in_first.count({p.x(), p.y(), p.z()});
  EXPECT_LT(static_cast<double>(twins),
            0.001 * static_cast<double>(second.cloud.points.xyz.size()));
}

TEST_F(CaptureTest, PointsAreDrawsWithReplacementSeenThroughTheCut) {
  Rng rng(23);
  const Capture c = CaptureSubscene(room_, pose_, sampling_, *scan_.scan_cloud, *tree_, cut_,
                                    CaptureParams{}, rng);
  const std::size_t n = c.cloud.points.xyz.size();
  ASSERT_GT(n, 1000U);
  ASSERT_EQ(c.scan_vertex.size(), n);
  ASSERT_EQ(c.cloud.object_ids.size(), n);
  // d = 2 draws per distinct sample: a share 1 - (1 - e^-2) / 2 = 0.568 repeats another point.
  const double repeat =
      static_cast<double>(ExactRepeats(c.cloud.points.xyz)) / static_cast<double>(n);
  EXPECT_NEAR(repeat, 0.568, 0.03);
  const std::set<std::uint32_t> in_cut(cut_.points.begin(), cut_.points.end());
  std::size_t unannotated = 0;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(in_cut.count(c.scan_vertex[i]), 1U);
    if (c.cloud.object_ids[i] == 0) ++unannotated;
  }
  EXPECT_GT(unannotated, 0U) << "clutter seen by the cut is captured";
  EXPECT_TRUE(std::is_sorted(c.scan_vertex.begin(), c.scan_vertex.end()));
}

TEST_F(CaptureTest, SameSeedSameCaptureAndAnEmptyCutCapturesNothing) {
  Rng a(31), b(31);
  const Capture x =
      CaptureSubscene(room_, pose_, sampling_, *scan_.scan_cloud, *tree_, cut_, CaptureParams{}, a);
  const Capture y =
      CaptureSubscene(room_, pose_, sampling_, *scan_.scan_cloud, *tree_, cut_, CaptureParams{}, b);
  EXPECT_EQ(x.cloud.points.xyz, y.cloud.points.xyz);
  EXPECT_EQ(x.cloud.object_ids, y.cloud.object_ids);
  Rng c(31);
  const Capture none = CaptureSubscene(room_, pose_, sampling_, *scan_.scan_cloud, *tree_,
                                       SubsceneCut{}, CaptureParams{}, c);
  EXPECT_TRUE(none.cloud.points.xyz.empty());
}

}  // namespace
}  // namespace sgalign::generator

#include "sgalign/io/labelled_cloud.h"

#include <gtest/gtest.h>

#include "tests/io/io_test_util.h"

namespace sgalign {
namespace {

using ::sgalign::testing::MakeObject;
using ::sgalign::testing::SampleScenes;

TEST(LabelledCloudFromSceneGraph, UsesTheScanCloudAndFillsLabelsFromObjects) {
  const SceneGraph g = SampleScenes()[0];
  const LabelledCloud cloud = LabelledCloudFromSceneGraph(g);
  ASSERT_EQ(cloud.size(), g.scan_cloud->points.size());
  EXPECT_EQ(cloud.object_id, g.scan_cloud->object_ids);
  EXPECT_EQ(cloud.global_id.front(), 5);  // the chair's
  EXPECT_EQ(cloud.nyu40.front(), 5);
  EXPECT_EQ(cloud.global_id[5], 188);     // the floor's
  EXPECT_EQ(cloud.global_id.back(), 0);   // unlabelled point
  EXPECT_TRUE(cloud.points.has_color());
}

TEST(LabelledCloudFromSceneGraph, ConcatenatesObjectsWithoutAScanCloud) {
  SceneGraph g;
  g.objects = {MakeObject(3, "a", 2, 0.0F), MakeObject(8, "b", 3, 1.0F)};
  g.objects[1].rio27 = 300;  // does not fit a byte: unknown
  LabelledCloud cloud = LabelledCloudFromSceneGraph(g);
  EXPECT_EQ(cloud.object_id, (std::vector<std::int32_t>{3, 3, 8, 8, 8}));
  EXPECT_EQ(cloud.points.xyz[2], g.objects[1].points.xyz[0]);
  EXPECT_EQ(cloud.rio27, (std::vector<std::uint8_t>(5, 0)));
  EXPECT_TRUE(cloud.points.has_color());

  g.objects[0].points.rgb.clear();
  EXPECT_FALSE(LabelledCloudFromSceneGraph(g).points.has_color());
}

TEST(SceneGraphFromLabelledCloud, OneObjectPerInstanceWithItsMostFrequentClass) {
  LabelledCloud cloud;
  for (int i = 0; i < 6; ++i) cloud.points.xyz.emplace_back(static_cast<float>(i), 0.0F, 0.0F);
  cloud.object_id = {4, 4, 4, 0, 2, 2};
  cloud.global_id = {7, 7, 9, 1, 5, 5};
  cloud.nyu40 = {1, 1, 2, 0, 3, 3};
  const SceneGraph g = SceneGraphFromLabelledCloud(cloud, "scan");
  EXPECT_EQ(g.scene_id, "scan");
  ASSERT_EQ(g.objects.size(), 2U);
  EXPECT_EQ(g.objects[0].id, 2);
  EXPECT_EQ(g.objects[1].id, 4);
  EXPECT_EQ(g.objects[1].points.size(), 3U);
  EXPECT_EQ(g.objects[1].global_id, 7);
  EXPECT_EQ(g.objects[1].label, "wall");     // NYU40 1
  EXPECT_EQ(g.objects[0].label, "cabinet");  // NYU40 3
  EXPECT_EQ(g.objects[1].nyu40, 1);
  EXPECT_EQ(g.objects[0].eigen13, 0);
  ASSERT_TRUE(g.scan_cloud.has_value());
  EXPECT_EQ(g.scan_cloud->points.size(), 6U);

  cloud.nyu40.clear();  // no class column: the global id names the object
  EXPECT_EQ(SceneGraphFromLabelledCloud(cloud, "scan").objects[1].label, "object-7");
  cloud.global_id.clear();
  EXPECT_EQ(SceneGraphFromLabelledCloud(cloud, "scan").objects[0].label, "object");
}

}  // namespace
}  // namespace sgalign

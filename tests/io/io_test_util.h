// Shared helpers of the io tests: a temporary folder removed at the end of each test, raw file
// writes, and small scene graphs with every field set.
#pragma once

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "sgalign/core/scene_graph.h"

namespace sgalign::testing {

// A fresh folder under the system temp folder, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "sgalign-io-XXXXXX").string();
    const char* made = ::mkdtemp(pattern.data());
    EXPECT_NE(made, nullptr);
    path_ = pattern;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(std::string_view name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void WriteRaw(const std::filesystem::path& file, std::string_view bytes) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << file;
}

inline std::string ReadRaw(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::filesystem::path TestData(std::string_view relative) {
  return std::filesystem::path(SGALIGN_TEST_DATA_DIR) / relative;
}

// Object with `n` points on a small grid starting at `origin`, optionally coloured.
inline SceneObject MakeObject(std::int32_t id, std::string label, int n, float origin,
                              bool colour = true) {
  SceneObject o;
  o.id = id;
  o.label = std::move(label);
  for (int i = 0; i < n; ++i) {
    o.points.xyz.emplace_back(origin + 0.1F * static_cast<float>(i), origin - 0.37F,
                              0.001F * static_cast<float>(i * i));
    if (colour) {
      o.points.rgb.push_back({static_cast<std::uint8_t>(10 * i), static_cast<std::uint8_t>(id),
                              static_cast<std::uint8_t>(255 - i)});
    }
  }
  return o;
}

// Two-scene sample with attributes, metadata, relationships and a scan cloud on the first.
inline std::vector<SceneGraph> SampleScenes() {
  SceneGraph a;
  a.scene_id = "scan-a";
  SceneObject chair = MakeObject(4, "chair", 5, 1.0F);
  chair.attributes = {{"color", {"white", "grey"}}, {"shape", {"square"}}};
  chair.global_id = 5;
  chair.nyu40 = 5;
  chair.eigen13 = 4;
  chair.rio27 = 5;
  chair.ply_color = "#bcbd22";
  chair.affordances = {"sitting"};
  SceneObject floor = MakeObject(1, "floor", 7, -2.0F);
  floor.attributes = {{"material", {"wooden"}}};
  floor.global_id = 188;
  floor.nyu40 = 2;
  SceneObject table = MakeObject(9, "table \"big\" \\ ü", 3, 0.5F);
  a.objects = {chair, floor, table};
  a.relationships = {{4, 1, 15}, {9, 1, 15}, {4, 9, 6}, {9, 4, 0}};
  ScanCloud scan;
  for (const SceneObject& o : a.objects) {
    scan.points.xyz.insert(scan.points.xyz.end(), o.points.xyz.begin(), o.points.xyz.end());
    scan.points.rgb.insert(scan.points.rgb.end(), o.points.rgb.begin(), o.points.rgb.end());
    scan.object_ids.insert(scan.object_ids.end(), o.points.size(), o.id);
  }
  scan.points.xyz.emplace_back(9.0F, 9.0F, 9.0F);
  scan.points.rgb.push_back({1, 2, 3});
  scan.object_ids.push_back(0);
  a.scan_cloud = scan;

  SceneGraph b;
  b.scene_id = "scan-b";
  b.objects = {MakeObject(2, "sofa", 4, 3.0F, false), MakeObject(3, "wall", 2, -1.0F, false)};
  b.relationships = {{2, 3, 6}};
  return {a, b};
}

inline void ExpectCloudsEqual(const PointCloud& expected, const PointCloud& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(expected.xyz[i], actual.xyz[i]) << "point " << i;
  }
  EXPECT_EQ(expected.rgb, actual.rgb);
}

// A graph-only object (no points): a centroid and an oriented box (30 degrees about z).
inline SceneObject MakePlacedObject(std::int32_t id, std::string label, float x) {
  SceneObject o;
  o.id = id;
  o.label = std::move(label);
  o.centroid = Eigen::Vector3f(x, 0.25F, 0.5F);
  ObjectBox box;
  box.centre = Eigen::Vector3f(x, 0.25F, 0.45F);
  box.size = Eigen::Vector3f(0.6F, 0.4F, 0.9F);
  const float c = std::cos(0.5235988F);
  const float s = std::sin(0.5235988F);
  box.rotation << c, -s, 0.F, s, c, 0.F, 0.F, 0.F, 1.F;
  o.box = box;
  return o;
}

inline void ExpectPlacementEqual(const SceneObject& e, const SceneObject& a) {
  ASSERT_EQ(e.centroid.has_value(), a.centroid.has_value()) << "object " << e.id;
  if (e.centroid) {
    EXPECT_EQ(*e.centroid, *a.centroid) << "object " << e.id;
  }
  ASSERT_EQ(e.box.has_value(), a.box.has_value()) << "object " << e.id;
  if (e.box) {
    EXPECT_EQ(e.box->centre, a.box->centre) << "object " << e.id;
    EXPECT_EQ(e.box->size, a.box->size) << "object " << e.id;
    EXPECT_EQ(e.box->rotation, a.box->rotation) << "object " << e.id;
  }
}

inline void ExpectObjectsEqual(const SceneObject& e, const SceneObject& a) {
  EXPECT_EQ(e.id, a.id);
  EXPECT_EQ(e.label, a.label);
  EXPECT_EQ(e.attributes, a.attributes);
  EXPECT_EQ(e.global_id, a.global_id);
  EXPECT_EQ(e.nyu40, a.nyu40);
  EXPECT_EQ(e.eigen13, a.eigen13);
  EXPECT_EQ(e.rio27, a.rio27);
  EXPECT_EQ(e.ply_color, a.ply_color);
  EXPECT_EQ(e.affordances, a.affordances);
  ExpectPlacementEqual(e, a);
  ExpectCloudsEqual(e.points, a.points);
}

inline void ExpectScenesEqual(const SceneGraph& e, const SceneGraph& a) {
  EXPECT_EQ(e.scene_id, a.scene_id);
  ASSERT_EQ(e.objects.size(), a.objects.size());
  for (std::size_t k = 0; k < e.objects.size(); ++k) ExpectObjectsEqual(e.objects[k], a.objects[k]);
  EXPECT_EQ(e.relationships, a.relationships);
  ASSERT_EQ(e.scan_cloud.has_value(), a.scan_cloud.has_value());
  if (e.scan_cloud) {
    ExpectCloudsEqual(e.scan_cloud->points, a.scan_cloud->points);
    EXPECT_EQ(e.scan_cloud->object_ids, a.scan_cloud->object_ids);
  }
}

}  // namespace sgalign::testing

// The project's scene-graph JSON (docs/scene-graph-format.md) from untrusted text: the reader
// with its validation; and every file it accepts, written back by the writer, must read back to
// the same scenes (the writer's promise: the shortest text that reads back to the same float).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz/fuzz_check.h"
#include "sgalign/io/scene_json.h"

namespace {

using sgalign::PointCloud;
using sgalign::SceneGraph;
using sgalign::SceneObject;

// Value equality (-0 equals 0: the text "-0" may come back as an integer).
bool SameCloud(const PointCloud& a, const PointCloud& b) {
  if (a.xyz.size() != b.xyz.size() || a.rgb != b.rgb) return false;
  for (std::size_t i = 0; i < a.xyz.size(); ++i) {
    if (a.xyz[i] != b.xyz[i]) return false;
  }
  return true;
}

bool SameObject(const SceneObject& a, const SceneObject& b) {
  return a.id == b.id && a.label == b.label && a.attributes == b.attributes &&
         SameCloud(a.points, b.points) && a.global_id == b.global_id && a.nyu40 == b.nyu40 &&
         a.eigen13 == b.eigen13 && a.rio27 == b.rio27 && a.ply_color == b.ply_color &&
         a.affordances == b.affordances && a.centroid == b.centroid &&
         a.box.has_value() == b.box.has_value() &&
         (!a.box || (a.box->centre == b.box->centre && a.box->size == b.box->size &&
                     a.box->rotation == b.box->rotation));
}

bool SameScene(const SceneGraph& a, const SceneGraph& b) {
  if (a.scene_id != b.scene_id || a.objects.size() != b.objects.size() ||
      a.relationships != b.relationships || a.scan_cloud.has_value() != b.scan_cloud.has_value()) {
    return false;
  }
  for (std::size_t k = 0; k < a.objects.size(); ++k) {
    if (!SameObject(a.objects[k], b.objects[k])) return false;
  }
  return !a.scan_cloud || (SameCloud(a.scan_cloud->points, b.scan_cloud->points) &&
                           a.scan_cloud->object_ids == b.scan_cloud->object_ids);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto scenes = sgalign::ParseSceneGraphJson(text);
  if (!scenes.ok()) return 0;
  const std::string written = sgalign::SceneGraphsToJson(*scenes);
  auto again = sgalign::ParseSceneGraphJson(written);
  sgalign::fuzz::Check(again.ok(), "the writer's output of accepted scenes is read back");
  sgalign::fuzz::Check(again->size() == scenes->size(), "as many scenes read back as written");
  for (std::size_t s = 0; s < scenes->size(); ++s) {
    sgalign::fuzz::Check(SameScene((*scenes)[s], (*again)[s]),
                         "every scene reads back equal to what was written");
  }
  return 0;
}

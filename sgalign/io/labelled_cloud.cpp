#include "sgalign/io/labelled_cloud.h"

#include <algorithm>
#include <map>
#include <unordered_map>
#include <utility>

#include "sgalign/io/class_names.h"

namespace sgalign {
namespace {

std::uint8_t ClassByte(std::int32_t value) {
  return (value >= 0 && value <= 255) ? static_cast<std::uint8_t>(value) : std::uint8_t{0};
}

// Fills the class labels of every point from the metadata of the object owning it.
void FillClassLabels(const SceneGraph& graph, LabelledCloud& cloud) {
  std::unordered_map<std::int32_t, const SceneObject*> by_id;
  by_id.reserve(graph.objects.size());
  for (const SceneObject& o : graph.objects) by_id.emplace(o.id, &o);
  const std::size_t n = cloud.object_id.size();
  cloud.global_id.assign(n, 0);
  cloud.nyu40.assign(n, 0);
  cloud.eigen13.assign(n, 0);
  cloud.rio27.assign(n, 0);
  const SceneObject* last = nullptr;
  std::int32_t last_id = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t id = cloud.object_id[i];
    if (last == nullptr || id != last_id) {
      auto it = by_id.find(id);
      last = it == by_id.end() ? nullptr : it->second;
      last_id = id;
      if (last == nullptr) continue;
    }
    cloud.global_id[i] = last->global_id;
    cloud.nyu40[i] = ClassByte(last->nyu40);
    cloud.eigen13[i] = ClassByte(last->eigen13);
    cloud.rio27[i] = ClassByte(last->rio27);
  }
}

// The most frequent value among values[i] for i in rows; ties go to the smaller value.
template <typename T>
std::int32_t MostFrequent(const std::vector<T>& values, const std::vector<std::size_t>& rows) {
  if (values.empty()) return 0;
  std::map<std::int64_t, std::size_t> counts;
  for (std::size_t i : rows) ++counts[static_cast<std::int64_t>(values[i])];
  auto best = counts.begin();
  for (auto it = counts.begin(); it != counts.end(); ++it) {
    if (it->second > best->second) best = it;
  }
  return best == counts.end() ? 0 : static_cast<std::int32_t>(best->first);
}

}  // namespace

SceneGraph SceneGraphFromLabelledCloud(const LabelledCloud& cloud, std::string scene_id) {
  SceneGraph g;
  g.scene_id = std::move(scene_id);
  std::map<std::int32_t, std::vector<std::size_t>> rows_of;
  for (std::size_t i = 0; i < cloud.object_id.size() && i < cloud.size(); ++i) {
    if (cloud.object_id[i] != 0) rows_of[cloud.object_id[i]].push_back(i);
  }
  const bool colour = cloud.points.has_color() && cloud.points.rgb.size() == cloud.size();
  auto labels_usable = [&cloud](std::size_t n) { return n == cloud.size(); };
  g.objects.reserve(rows_of.size());
  for (const auto& [id, rows] : rows_of) {
    SceneObject o;
    o.id = id;
    o.points.xyz.reserve(rows.size());
    if (colour) o.points.rgb.reserve(rows.size());
    for (std::size_t i : rows) {
      o.points.xyz.push_back(cloud.points.xyz[i]);
      if (colour) o.points.rgb.push_back(cloud.points.rgb[i]);
    }
    if (labels_usable(cloud.global_id.size())) o.global_id = MostFrequent(cloud.global_id, rows);
    if (labels_usable(cloud.nyu40.size())) o.nyu40 = MostFrequent(cloud.nyu40, rows);
    if (labels_usable(cloud.eigen13.size())) o.eigen13 = MostFrequent(cloud.eigen13, rows);
    if (labels_usable(cloud.rio27.size())) o.rio27 = MostFrequent(cloud.rio27, rows);
    o.label = ObjectLabelFromClassIds({.global_id = o.global_id,
                                       .nyu40 = o.nyu40,
                                       .eigen13 = o.eigen13,
                                       .rio27 = o.rio27,
                                       .has_global_id = labels_usable(cloud.global_id.size())});
    g.objects.push_back(std::move(o));
  }
  g.scan_cloud = ScanCloud{cloud.points, cloud.object_id};
  return g;
}

LabelledCloud LabelledCloudFromSceneGraph(const SceneGraph& graph) {
  LabelledCloud cloud;
  if (graph.scan_cloud && !graph.scan_cloud->object_ids.empty()) {
    cloud.points = graph.scan_cloud->points;
    cloud.object_id = graph.scan_cloud->object_ids;
  } else {
    const std::size_t n = graph.TotalObjectPoints();
    const bool colour = !graph.objects.empty() &&
                        std::all_of(graph.objects.begin(), graph.objects.end(),
                                    [](const SceneObject& o) {
                                      return o.points.has_color() &&
                                             o.points.rgb.size() == o.points.xyz.size();
                                    });
    cloud.points.xyz.reserve(n);
    if (colour) cloud.points.rgb.reserve(n);
    cloud.object_id.reserve(n);
    for (const SceneObject& o : graph.objects) {
      cloud.points.xyz.insert(cloud.points.xyz.end(), o.points.xyz.begin(), o.points.xyz.end());
      if (colour) {
        cloud.points.rgb.insert(cloud.points.rgb.end(), o.points.rgb.begin(), o.points.rgb.end());
      }
      cloud.object_id.insert(cloud.object_id.end(), o.points.size(), o.id);
    }
  }
  FillClassLabels(graph, cloud);
  return cloud;
}

}  // namespace sgalign

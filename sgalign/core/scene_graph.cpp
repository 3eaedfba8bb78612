#include "sgalign/core/scene_graph.h"

#include <algorithm>
#include <utility>

namespace sgalign {

const SceneObject* SceneGraph::FindObject(std::int32_t id) const {
  auto it = std::find_if(objects.begin(), objects.end(),
                         [id](const SceneObject& o) { return o.id == id; });
  return it == objects.end() ? nullptr : &*it;
}

SceneObject* SceneGraph::FindObject(std::int32_t id) {
  return const_cast<SceneObject*>(std::as_const(*this).FindObject(id));  // NOLINT
}

std::size_t SceneGraph::TotalObjectPoints() const {
  std::size_t n = 0;
  for (const auto& o : objects) n += o.points.size();
  return n;
}

bool SceneGraph::IsGraphOnly() const {
  return std::all_of(objects.begin(), objects.end(),
                     [](const SceneObject& o) { return o.points.empty(); });
}

std::optional<Eigen::Vector3f> ObjectPosition(const SceneObject& object) {
  if (!object.points.empty()) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : object.points.xyz) sum += p.cast<double>();
    return (sum / static_cast<double>(object.points.size())).cast<float>();
  }
  if (object.centroid) return object.centroid;
  if (object.box) return object.box->centre;
  return std::nullopt;
}

}  // namespace sgalign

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

}  // namespace sgalign

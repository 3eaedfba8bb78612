#include "tests/service/test_scenes.h"

#include <array>

namespace sgalign::service::testing {

SceneGraph MakeScene(const std::string& scene_id, int objects, Eigen::Vector3f shift,
                     int points_per_object) {
  static constexpr std::array<const char*, 6> kLabels = {"chair", "table", "sofa",
                                                         "lamp",  "bed",   "door"};
  SceneGraph scene;
  scene.scene_id = scene_id;
  for (int i = 0; i < objects; ++i) {
    SceneObject o;
    o.id = i + 1;
    o.label = kLabels[static_cast<std::size_t>(i) % kLabels.size()];
    o.attributes["color"] = {"white"};
    for (int k = 0; k < points_per_object; ++k) {
      o.points.xyz.emplace_back(Eigen::Vector3f(static_cast<float>(i), 0.1F * static_cast<float>(k),
                                                0.5F) + shift);
      o.points.rgb.push_back({static_cast<std::uint8_t>(10 * i), 20, 30});
    }
    scene.objects.push_back(std::move(o));
  }
  for (int i = 1; i < objects; ++i) scene.relationships.push_back({i, i + 1, 1});
  return scene;
}

}  // namespace sgalign::service::testing

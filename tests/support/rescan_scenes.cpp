#include "tests/support/rescan_scenes.h"

#include <string>
#include <utility>
#include <vector>

#include "sgalign/geometry/rigid_transform.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

constexpr float kDensity = 900.F;  // points per m^2
constexpr float kNoise = 0.003F;

Eigen::Matrix4f Pose(float x, float y, float z, float yaw = 0.F) {
  return YawTranslationTransform(yaw, Eigen::Vector3f(x, y, z));
}

SceneObject Object(std::int32_t id, std::string label, std::vector<Eigen::Vector3f> points) {
  SceneObject o;
  o.id = id;
  o.label = std::move(label);
  o.points.xyz = std::move(points);
  return o;
}

// The room in the reference frame; `rescan` applies the changes. Points sampled with `seed`.
struct RoomChanges {
  Eigen::Matrix4f moved_motion = Eigen::Matrix4f::Identity();  // of object 4, reference frame
  bool rescan = false;
};

SceneGraph MakeRoom(const RoomChanges& changes, std::uint64_t seed) {
  SyntheticRng rng(seed);
  SceneGraph g;
  g.scene_id = changes.rescan ? "rescan" : "reference";
  g.objects.push_back(Object(
      1, "floor", SamplePlanarPatch({0, 0, 0}, {6, 0, 0}, {0, 5, 0}, kDensity, kNoise, rng)));
  g.objects.push_back(Object(
      2, "wall", SamplePlanarPatch({0, 0, 0}, {6, 0, 0}, {0, 0, 2.5F}, kDensity, kNoise, rng)));
  g.objects.push_back(Object(
      3, "table",
      SampleBoxSurface({1.4F, 0.8F, 0.75F}, Pose(1.5F, 3.F, 0.375F), kDensity, kNoise, rng)));
  // The L-shaped object has no symmetry: its motion is determined.
  std::vector<Eigen::Vector3f> l_shape = SampleLShapedObject(kDensity, kNoise, rng);
  const Eigen::Matrix4f l_pose = Pose(4.F, 2.F, 0.45F, 0.3F);
  const Eigen::Matrix4f l_where =
      changes.rescan ? Eigen::Matrix4f(changes.moved_motion * l_pose) : l_pose;
  g.objects.push_back(Object(4, "sofa", TransformPoints(l_where, l_shape)));
  g.objects.push_back(Object(
      5, "cabinet",
      SampleBoxSurface({0.6F, 0.5F, 1.2F}, Pose(5.3F, 4.2F, 0.6F, 0.2F), kDensity, kNoise, rng)));
  std::vector<Eigen::Vector3f> box =
      SampleBoxSurface({0.4F, 0.3F, 0.35F}, Pose(2.5F, 1.F, 0.175F, 0.7F), kDensity, kNoise, rng);
  if (!changes.rescan) g.objects.push_back(Object(6, "box", std::move(box)));  // removed
  g.objects.push_back(Object(7, changes.rescan ? "cushion" : "pillow",
                             SampleBoxSurface({0.45F, 0.45F, 0.15F}, Pose(1.2F, 3.1F, 0.825F, 0.4F),
                                              kDensity, kNoise, rng)));
  if (changes.rescan) {  // added: a bag on the floor
    g.objects.push_back(Object(9, "bag",
                               SampleBoxSurface({0.35F, 0.2F, 0.4F}, Pose(0.8F, 1.5F, 0.2F, 1.1F),
                                                kDensity, kNoise, rng)));
  }
  return g;
}

}  // namespace

SceneGraph MovedSceneGraph(SceneGraph graph, const Eigen::Matrix4f& transform) {
  for (SceneObject& o : graph.objects) o.points.xyz = TransformPoints(transform, o.points.xyz);
  return graph;
}

SceneGraph MakeSyntheticRescanRoom(std::uint64_t seed) { return MakeRoom({}, seed); }

SyntheticRescan MakeSyntheticRescan(const Eigen::Matrix4f& rescan_to_reference,
                                    std::uint64_t reference_seed, std::uint64_t rescan_seed,
                                    const Eigen::Vector3f& shift, float yaw) {
  SyntheticRescan f;
  // The sofa turned about its own centre and pushed.
  f.moved_centre = Eigen::Vector3f(4.F, 2.F, 0.45F);
  const Eigen::Vector3f& centre = f.moved_centre;
  f.motion = Pose(centre.x() + shift.x(), centre.y() + shift.y(), centre.z() + shift.z(), yaw) *
             Pose(-centre.x(), -centre.y(), -centre.z());
  f.reference = MakeRoom({}, reference_seed);
  f.rescan_to_reference = rescan_to_reference;
  f.rescan = MovedSceneGraph(MakeRoom({f.motion, true}, rescan_seed),
                             InverseRigidTransform(rescan_to_reference));
  return f;
}

}  // namespace sgalign

#include "sgalign/pipeline/mosaic_map.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/voxel_downsample.h"

namespace sgalign {
namespace {

// A scene object by (scene index, position in the scene's objects).
struct ObjectKey {
  int scene = 0;
  int index = 0;
};

struct FusionCandidate {
  float score = 0.F;
  int a = 0;  // flat object numbers
  int b = 0;
};

// Disjoint groups of flat object numbers, each holding at most one object per scene.
class ObjectGroups {
 public:
  ObjectGroups(int count, std::vector<int> scene_of)
      : parent_(static_cast<std::size_t>(count)), scenes_(static_cast<std::size_t>(count)) {
    std::iota(parent_.begin(), parent_.end(), 0);
    for (int i = 0; i < count; ++i) scenes_[static_cast<std::size_t>(i)] = {scene_of[i]};
  }
  int Root(int i) {
    while (parent_[static_cast<std::size_t>(i)] != i) {
      auto& p = parent_[static_cast<std::size_t>(i)];
      p = parent_[static_cast<std::size_t>(p)];
      i = p;
    }
    return i;
  }
  // False (and nothing changes) when the two groups share a scene, or are one group already.
  bool Join(int a, int b) {
    a = Root(a);
    b = Root(b);
    if (a == b) return false;
    auto& sa = scenes_[static_cast<std::size_t>(a)];
    auto& sb = scenes_[static_cast<std::size_t>(b)];
    for (int s : sb) {
      if (sa.contains(s)) return false;
    }
    if (sa.size() < sb.size()) std::swap(a, b);
    parent_[static_cast<std::size_t>(b)] = a;
    auto& into = scenes_[static_cast<std::size_t>(a)];
    auto& from = scenes_[static_cast<std::size_t>(b)];
    into.insert(from.begin(), from.end());
    from.clear();
    return true;
  }

 private:
  std::vector<int> parent_;
  std::vector<std::set<int>> scenes_;  // valid at roots
};

Eigen::Vector3f Moved(const Eigen::Matrix4f& pose, const Eigen::Vector3f& p) {
  return pose.topLeftCorner<3, 3>() * p + pose.topRightCorner<3, 1>();
}

SceneObject PlacedObject(const SceneObject& object, const Eigen::Matrix4f& pose) {
  SceneObject out = object;
  for (Eigen::Vector3f& p : out.points.xyz) p = Moved(pose, p);
  if (out.centroid) out.centroid = Moved(pose, *out.centroid);
  if (out.box) {
    out.box->centre = Moved(pose, out.box->centre);
    out.box->rotation = pose.topLeftCorner<3, 3>() * out.box->rotation;
  }
  return out;
}

// The axis-aligned box of a placed object's points (or its one position when it has none).
struct PlacedExtent {
  Eigen::Vector3f lo;
  Eigen::Vector3f hi;
};

std::optional<PlacedExtent> ExtentOf(const SceneObject& object) {
  if (object.points.empty()) {
    const auto p = ObjectPosition(object);
    if (!p) return std::nullopt;
    return PlacedExtent{*p, *p};
  }
  PlacedExtent e{object.points.xyz.front(), object.points.xyz.front()};
  for (const Eigen::Vector3f& p : object.points.xyz) {
    e.lo = e.lo.cwiseMin(p);
    e.hi = e.hi.cwiseMax(p);
  }
  return e;
}

// The two boxes, each grown by `margin`, intersect.
bool Near(const PlacedExtent& a, const PlacedExtent& b, float margin) {
  for (int k = 0; k < 3; ++k) {
    if (a.lo[k] - margin > b.hi[k] + margin || b.lo[k] - margin > a.hi[k] + margin) return false;
  }
  return true;
}

// The share of (at most 256 of) the smaller object's points within `distance` of the other's.
// Objects without points (graph-only scenes) share everything once their boxes meet.
float SharedShare(const SceneObject& a, const SceneObject& b, float distance) {
  const SceneObject& small = a.points.size() <= b.points.size() ? a : b;
  const SceneObject& large = &small == &a ? b : a;
  if (small.points.empty() || large.points.empty()) return 1.F;
  const PointKdTree tree(large.points.xyz);
  const std::vector<Eigen::Vector3f> probe = SpreadSubsample(small.points.xyz, 256);
  const float d2 = distance * distance;
  int near = 0;
  for (const Eigen::Vector3f& p : probe) near += tree.NearestWithin(p, d2) ? 1 : 0;
  return static_cast<float>(near) / static_cast<float>(probe.size());
}

}  // namespace

StatusOr<MosaicMap> BuildMosaicMap(std::span<const SceneGraph* const> scenes,
                                   std::span<const std::optional<Eigen::Matrix4f>> poses,
                                   std::span<const MosaicEdge> edges,
                                   const MosaicMapConfig& config) {
  if (poses.size() != scenes.size()) {
    return InvalidArgument("mosaic map: {} poses for {} scenes", poses.size(), scenes.size());
  }
  if (!(std::isfinite(config.fuse_distance) && config.fuse_distance > 0.F)) {
    return InvalidArgument("mosaic map: fuse_distance {} must be a finite number > 0 (metres)",
                           config.fuse_distance);
  }
  if (!(config.min_shared >= 0.F && config.min_shared <= 1.F)) {
    return InvalidArgument("mosaic map: min_shared {} must be in [0, 1]", config.min_shared);
  }
  if (!(std::isfinite(config.fused_voxel) && config.fused_voxel >= 0.F)) {
    return InvalidArgument("mosaic map: fused_voxel {} must be a finite number >= 0 (metres)",
                           config.fused_voxel);
  }
  const int n = static_cast<int>(scenes.size());
  int placed = 0;
  for (int s = 0; s < n; ++s) {
    if (scenes[static_cast<std::size_t>(s)] == nullptr) {
      return InvalidArgument("mosaic map: scene {} is null", s);
    }
    const auto& pose = poses[static_cast<std::size_t>(s)];
    if (!pose) continue;
    if (!pose->allFinite())
      return InvalidArgument("mosaic map: the pose of scene {} is not finite", s);
    ++placed;
  }
  if (placed == 0)
    return FailedPrecondition("mosaic map: the mosaic placed none of its {} scenes", n);
  for (const MosaicEdge& e : edges) {
    if (e.src_index < 0 || e.src_index >= n || e.ref_index < 0 || e.ref_index >= n) {
      return InvalidArgument("mosaic map: edge {} -> {} names a scene outside 0..{}", e.src_index,
                             e.ref_index, n - 1);
    }
  }

  // Every object of the placed scenes, moved into the mosaic's frame.
  std::vector<ObjectKey> keys;
  std::vector<int> scene_of;
  std::vector<SceneObject> placed_objects;
  std::vector<std::map<std::int32_t, int>> flat_of(static_cast<std::size_t>(n));
  for (int s = 0; s < n; ++s) {
    const auto& pose = poses[static_cast<std::size_t>(s)];
    if (!pose) continue;
    const SceneGraph& scene = *scenes[static_cast<std::size_t>(s)];
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      flat_of[static_cast<std::size_t>(s)][scene.objects[i].id] = static_cast<int>(keys.size());
      keys.push_back({s, static_cast<int>(i)});
      scene_of.push_back(s);
      placed_objects.push_back(PlacedObject(scene.objects[i], *pose));
    }
  }
  const int count = static_cast<int>(keys.size());
  std::vector<std::optional<PlacedExtent>> extents(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    extents[static_cast<std::size_t>(i)] = ExtentOf(placed_objects[static_cast<std::size_t>(i)]);
  }

  // The kept edges' node matches whose placed centres agree, best first.
  std::vector<FusionCandidate> candidates;
  for (const MosaicEdge& e : edges) {
    if (!e.registration.success) continue;
    const auto& src_ids = flat_of[static_cast<std::size_t>(e.src_index)];
    const auto& ref_ids = flat_of[static_cast<std::size_t>(e.ref_index)];
    if (src_ids.empty() || ref_ids.empty()) continue;  // an unplaced scene
    for (const NodeMatch& m : e.registration.matches_used) {
      const auto a = src_ids.find(m.src_id);
      if (a == src_ids.end()) continue;
      for (const MatchCandidate& c : m.candidates) {
        const auto b = ref_ids.find(c.ref_id);
        if (b == ref_ids.end()) continue;
        const auto& ea = extents[static_cast<std::size_t>(a->second)];
        const auto& eb = extents[static_cast<std::size_t>(b->second)];
        if (!ea || !eb || !Near(*ea, *eb, config.fuse_distance)) continue;
        const SceneObject& oa = placed_objects[static_cast<std::size_t>(a->second)];
        const SceneObject& ob = placed_objects[static_cast<std::size_t>(b->second)];
        if (config.same_label && oa.label != ob.label) continue;
        if (SharedShare(oa, ob, config.fuse_distance) < config.min_shared) {
          continue;
        }
        candidates.push_back({c.score, a->second, b->second});
      }
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const FusionCandidate& x, const FusionCandidate& y) {
                     return std::tie(y.score, x.a, x.b) < std::tie(x.score, y.a, y.b);
                   });
  ObjectGroups groups(count, scene_of);
  for (const FusionCandidate& c : candidates) groups.Join(c.a, c.b);

  // Map ids in the order of each group's first member.
  MosaicMap out;
  out.placed_scenes = placed;
  out.map.scene_id = "mosaic-map";
  std::map<int, std::int32_t> id_of_root;
  std::vector<std::int32_t> map_id(static_cast<std::size_t>(count));
  std::vector<std::vector<int>> members;
  for (int i = 0; i < count; ++i) {
    const int root = groups.Root(i);
    auto [it, inserted] =
        id_of_root.emplace(root, static_cast<std::int32_t>(id_of_root.size() + 1));
    if (inserted) members.emplace_back();
    map_id[static_cast<std::size_t>(i)] = it->second;
    members[static_cast<std::size_t>(it->second - 1)].push_back(i);
  }
  for (std::size_t m = 0; m < members.size(); ++m) {
    const std::vector<int>& group = members[m];
    int largest = group.front();
    for (int i : group) {
      if (placed_objects[static_cast<std::size_t>(i)].points.size() >
          placed_objects[static_cast<std::size_t>(largest)].points.size()) {
        largest = i;
      }
    }
    SceneObject object = placed_objects[static_cast<std::size_t>(largest)];
    object.id = static_cast<std::int32_t>(m + 1);
    if (group.size() > 1) {
      ++out.fused_objects;
      std::vector<Eigen::Vector3f> all;
      for (int i : group) {
        const auto& xyz = placed_objects[static_cast<std::size_t>(i)].points.xyz;
        all.insert(all.end(), xyz.begin(), xyz.end());
      }
      if (!all.empty()) {
        object.points.xyz =
            config.fused_voxel > 0.F ? VoxelDownsample(all, config.fused_voxel) : std::move(all);
        object.points.rgb.clear();  // colours do not survive averaging points of several captures
      }
    }
    std::vector<MapObjectSource> sources;
    for (int i : group) {
      const ObjectKey& k = keys[static_cast<std::size_t>(i)];
      sources.push_back({k.scene, scenes[static_cast<std::size_t>(k.scene)]
                                      ->objects[static_cast<std::size_t>(k.index)]
                                      .id});
    }
    out.sources.push_back(std::move(sources));
    out.map.objects.push_back(std::move(object));
  }

  std::set<std::tuple<std::int32_t, std::int32_t, std::int32_t>> seen;
  for (int s = 0; s < n; ++s) {
    const auto& ids = flat_of[static_cast<std::size_t>(s)];
    if (ids.empty()) continue;
    for (const Relationship& r : scenes[static_cast<std::size_t>(s)]->relationships) {
      const auto a = ids.find(r.subject_id);
      const auto b = ids.find(r.object_id);
      if (a == ids.end() || b == ids.end()) continue;
      const std::int32_t sa = map_id[static_cast<std::size_t>(a->second)];
      const std::int32_t sb = map_id[static_cast<std::size_t>(b->second)];
      if (sa == sb || !seen.insert({sa, sb, r.predicate}).second) continue;
      out.map.relationships.push_back({sa, sb, r.predicate});
    }
  }
  return out;
}

}  // namespace sgalign

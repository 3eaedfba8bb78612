#include "tests/support/synthetic_scenes.h"

#include <array>
#include <map>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

#include "sgalign/geometry/rigid_transform.h"

namespace sgalign {

double SyntheticRng::Uniform() {
  return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);  // 53 bits
}
float SyntheticRng::Uniform(float lo, float hi) {
  return lo + static_cast<float>(Uniform()) * (hi - lo);
}
float SyntheticRng::Normal(float sigma) {
  const double u1 = 1.0 - Uniform();  // (0, 1]
  const double u2 = Uniform();
  return sigma * static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2));
}
int SyntheticRng::Below(int n) {
  return std::min(n - 1, static_cast<int>(Uniform() * n));
}

std::vector<Eigen::Vector3f> SampleBoxSurface(const Eigen::Vector3f& size, const Eigen::Matrix4f& pose,
                                              float density, float noise_sigma, SyntheticRng& rng) {
  const float ax = size.y() * size.z();
  const float ay = size.x() * size.z();
  const float az = size.x() * size.y();
  const float area = 2.F * (ax + ay + az);
  const int count = static_cast<int>(std::lround(area * density));
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(count));
  const Eigen::Vector3f half = size / 2.F;
  for (int i = 0; i < count; ++i) {
    // Pick a face with probability proportional to its area, then a uniform point on it.
    float u = rng.Uniform(0.F, area);
    Eigen::Vector3f p(rng.Uniform(-half.x(), half.x()), rng.Uniform(-half.y(), half.y()),
                      rng.Uniform(-half.z(), half.z()));
    const float sign = rng.Uniform() < 0.5 ? -1.F : 1.F;
    if (u < 2.F * ax) {
      p.x() = sign * half.x();
    } else if (u < 2.F * (ax + ay)) {
      p.y() = sign * half.y();
    } else {
      p.z() = sign * half.z();
    }
    p += Eigen::Vector3f(rng.Normal(noise_sigma), rng.Normal(noise_sigma), rng.Normal(noise_sigma));
    out.push_back(TransformPoint(pose, p));
  }
  return out;
}

std::vector<Eigen::Vector3f> SamplePlanarPatch(const Eigen::Vector3f& corner, const Eigen::Vector3f& u,
                                               const Eigen::Vector3f& v, float density,
                                               float noise_sigma, SyntheticRng& rng) {
  const int count = static_cast<int>(std::lround(u.cross(v).norm() * density));
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(std::max(0, count)));
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3f p = corner + static_cast<float>(rng.Uniform()) * u + static_cast<float>(rng.Uniform()) * v;
    out.push_back(p + Eigen::Vector3f(rng.Normal(noise_sigma), rng.Normal(noise_sigma), rng.Normal(noise_sigma)));
  }
  return out;
}

namespace {

Eigen::Matrix4f At(float x, float y, float z) {
  return MakeRigidTransform(Eigen::Matrix3f::Identity(), Eigen::Vector3f(x, y, z));
}

void Append(std::vector<Eigen::Vector3f>& to, const std::vector<Eigen::Vector3f>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

struct Part {
  Eigen::Vector3f size;
  Eigen::Vector3f centre;  // in the object frame, z up from the floor
};

// Furniture as boxes in the object frame (origin on the floor at the object's centre).
std::vector<Part> FurnitureParts(int kind, SyntheticRng& rng, std::string& label) {
  std::vector<Part> parts;
  switch (kind) {
    case 0: {  // table
      label = "table";
      const float w = rng.Uniform(0.8F, 1.6F), d = rng.Uniform(0.6F, 0.9F), h = rng.Uniform(0.7F, 0.78F);
      parts.push_back({{w, d, 0.04F}, {0, 0, h - 0.02F}});
      for (float sx : {-1.F, 1.F})
        for (float sy : {-1.F, 1.F})
          parts.push_back({{0.05F, 0.05F, h - 0.04F}, {sx * (w / 2 - 0.06F), sy * (d / 2 - 0.06F), (h - 0.04F) / 2}});
      break;
    }
    case 1: {  // chair
      label = "chair";
      const float w = rng.Uniform(0.42F, 0.5F);
      parts.push_back({{w, w, 0.05F}, {0, 0, 0.45F}});
      parts.push_back({{w, 0.05F, 0.45F}, {0, w / 2 - 0.025F, 0.7F}});
      for (float sx : {-1.F, 1.F})
        for (float sy : {-1.F, 1.F})
          parts.push_back({{0.04F, 0.04F, 0.43F}, {sx * (w / 2 - 0.03F), sy * (w / 2 - 0.03F), 0.215F}});
      break;
    }
    case 2: {  // cabinet with a top drawer block
      label = "cabinet";
      const float w = rng.Uniform(0.5F, 1.2F), d = rng.Uniform(0.35F, 0.6F), h = rng.Uniform(0.6F, 1.2F);
      parts.push_back({{w, d, h}, {0, 0, h / 2}});
      parts.push_back({{w * 0.9F, 0.03F, 0.15F}, {0, -d / 2 - 0.015F, h - 0.12F}});
      break;
    }
    case 3: {  // sofa
      label = "sofa";
      const float w = rng.Uniform(1.5F, 2.2F), d = rng.Uniform(0.8F, 1.F);
      parts.push_back({{w, d, 0.42F}, {0, 0, 0.21F}});
      parts.push_back({{w, 0.2F, 0.45F}, {0, d / 2 - 0.1F, 0.645F}});
      parts.push_back({{0.2F, d, 0.25F}, {-w / 2 + 0.1F, 0, 0.545F}});
      parts.push_back({{0.2F, d, 0.25F}, {w / 2 - 0.1F, 0, 0.545F}});
      break;
    }
    case 4: {  // shelf
      label = "shelf";
      const float w = rng.Uniform(0.6F, 1.2F), d = 0.35F, h = rng.Uniform(1.2F, 2.F);
      parts.push_back({{0.03F, d, h}, {-w / 2, 0, h / 2}});
      parts.push_back({{0.03F, d, h}, {w / 2, 0, h / 2}});
      for (int s = 0; s < 4; ++s) parts.push_back({{w, d, 0.03F}, {0, 0, 0.05F + s * (h - 0.1F) / 3}});
      break;
    }
    case 5: {  // lamp
      label = "lamp";
      const float h = rng.Uniform(1.2F, 1.7F);
      parts.push_back({{0.3F, 0.3F, 0.04F}, {0, 0, 0.02F}});
      parts.push_back({{0.04F, 0.04F, h}, {0, 0, h / 2}});
      parts.push_back({{0.35F, 0.35F, 0.3F}, {0.1F, 0, h}});
      break;
    }
    case 6: {  // bed
      label = "bed";
      const float w = rng.Uniform(1.4F, 1.8F);
      parts.push_back({{w, 2.F, 0.5F}, {0, 0, 0.25F}});
      parts.push_back({{w, 0.06F, 1.F}, {0, 1.03F, 0.5F}});
      parts.push_back({{0.5F, 0.35F, 0.12F}, {-w / 4, 0.75F, 0.56F}});
      break;
    }
    default: {  // box / trash can / plant: a small block with a lid or pot
      label = kind == 7 ? "box" : (kind == 8 ? "trash can" : "plant");
      const float s = rng.Uniform(0.25F, 0.6F);
      parts.push_back({{s, s * rng.Uniform(0.7F, 1.3F), s}, {0, 0, s / 2}});
      parts.push_back({{s * 0.6F, s * 0.6F, s * 0.5F}, {s * 0.1F, 0, s + s * 0.25F}});
      break;
    }
  }
  return parts;
}

SceneObject MakeObject(std::int32_t id, std::string label, std::vector<Eigen::Vector3f> points) {
  SceneObject o;
  o.id = id;
  o.label = std::move(label);
  o.points.xyz = std::move(points);
  return o;
}

}  // namespace

std::vector<Eigen::Vector3f> SampleLShapedObject(float density, float noise_sigma, SyntheticRng& rng) {
  std::vector<Eigen::Vector3f> pts;
  Append(pts, SampleBoxSurface({1.2F, 0.3F, 0.4F}, At(0.F, -0.25F, 0.2F), density, noise_sigma, rng));
  Append(pts, SampleBoxSurface({0.3F, 0.8F, 0.4F}, At(-0.45F, 0.15F, 0.2F), density, noise_sigma, rng));
  Append(pts, SampleBoxSurface({0.3F, 0.3F, 0.5F}, At(0.4F, -0.25F, 0.65F), density, noise_sigma, rng));
  return pts;
}

Eigen::Matrix4f RandomRigidTransform(SyntheticRng& rng, float max_translation) {
  Eigen::Vector3f axis(rng.Normal(1.F), rng.Normal(1.F), rng.Normal(1.F));
  if (axis.norm() < 1e-6F) axis = Eigen::Vector3f::UnitZ();
  const float angle = rng.Uniform(0.F, 2.F * std::numbers::pi_v<float>);
  const Eigen::Vector3f t(rng.Uniform(-max_translation, max_translation),
                          rng.Uniform(-max_translation, max_translation),
                          rng.Uniform(-max_translation, max_translation));
  return MakeRigidTransform(Eigen::AngleAxisf(angle, axis.normalized()).toRotationMatrix(), t);
}

Eigen::Matrix4f RandomYawTransform(SyntheticRng& rng, float max_translation) {
  const float yaw = rng.Uniform(0.F, 2.F * std::numbers::pi_v<float>);
  const Eigen::Vector3f t(rng.Uniform(-max_translation, max_translation),
                          rng.Uniform(-max_translation, max_translation),
                          rng.Uniform(-max_translation / 4, max_translation / 4));
  return YawTranslationTransform(yaw, t);
}

SceneGraph MakeSyntheticRoom(const SyntheticRoomConfig& c) {
  SyntheticRng rng(c.seed);  // the room's geometry
  // The surface samples: a different sampling seed gives the same room sampled anew.
  SyntheticRng srng(c.sampling_seed != 0 ? c.sampling_seed : c.seed * 2654435761ULL + 1);
  SceneGraph room;
  room.scene_id = "synthetic-room-" + std::to_string(c.seed);
  std::int32_t next_id = 1;
  const float w = c.width, d = c.depth, h = c.height;
  room.objects.push_back(MakeObject(next_id++, "floor",
      SamplePlanarPatch({0, 0, 0}, {w, 0, 0}, {0, d, 0}, c.density, c.noise_sigma, srng)));
  // Walls in two segments each (3RScan splits walls into several instances).
  const std::array<Eigen::Vector3f, 4> corners = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(w, 0, 0),
                                                  Eigen::Vector3f(w, d, 0), Eigen::Vector3f(0, d, 0)};
  for (std::size_t side = 0; side < 4; ++side) {
    const Eigen::Vector3f a = corners[side];
    const Eigen::Vector3f half = (corners[(side + 1) % 4] - a) / 2.F;
    for (int seg = 0; seg < 2; ++seg) {
      room.objects.push_back(MakeObject(next_id++, "wall",
          SamplePlanarPatch(a + static_cast<float>(seg) * half, half, {0, 0, h}, c.density, c.noise_sigma, srng)));
    }
  }
  // Furniture on a jittered grid; a few identical chairs share one set of parts.
  const int cols = std::max(1, static_cast<int>(std::ceil(std::sqrt(c.furniture * w / d))));
  const int rows = std::max(1, (c.furniture + cols - 1) / cols);
  SyntheticRng chair_rng(c.seed * 7919 + 13);
  std::string chair_label;
  const std::vector<Part> chair_parts = FurnitureParts(1, chair_rng, chair_label);
  for (int i = 0; i < c.furniture; ++i) {
    const float cx = (static_cast<float>(i % cols) + 0.5F) * w / cols + rng.Uniform(-0.15F, 0.15F) * w / cols;
    const float cy = (static_cast<float>(i / cols) + 0.5F) * d / rows + rng.Uniform(-0.15F, 0.15F) * d / rows;
    std::string label;
    std::vector<Part> parts;
    if (i < c.identical_chairs) {
      parts = chair_parts;
      label = chair_label;
    } else {
      parts = FurnitureParts(rng.Below(10), rng, label);
    }
    const Eigen::Matrix4f pose =
        YawTranslationTransform(rng.Uniform(0.F, 2.F * std::numbers::pi_v<float>), Eigen::Vector3f(cx, cy, 0.F));
    std::vector<Eigen::Vector3f> pts;
    for (const auto& p : parts)
      Append(pts, SampleBoxSurface(p.size, pose * At(p.centre.x(), p.centre.y(), p.centre.z()), c.density, c.noise_sigma, srng));
    room.objects.push_back(MakeObject(next_id++, label, std::move(pts)));
  }
  ScanCloud scan;
  for (const auto& o : room.objects) {
    scan.points.xyz.insert(scan.points.xyz.end(), o.points.xyz.begin(), o.points.xyz.end());
    scan.object_ids.insert(scan.object_ids.end(), o.points.size(), o.id);
  }
  room.scan_cloud = std::move(scan);
  return room;
}

SyntheticPair MakeSyntheticPair(const SceneGraph& room, float room_width, const SyntheticPairConfig& c) {
  return MakeSyntheticPair(room, room, room_width, c);
}

SyntheticPair MakeSyntheticPair(const SceneGraph& source_room, const SceneGraph& reference_room,
                                float room_width, const SyntheticPairConfig& c) {
  SyntheticRng rng(c.seed);
  const Eigen::Matrix4f src_pose = RandomYawTransform(rng, c.max_translation);
  const Eigen::Matrix4f ref_pose = RandomYawTransform(rng, c.max_translation);
  const float src_max = c.source_max_x * room_width;
  const float ref_min = c.reference_min_x * room_width;
  SyntheticPair pair;
  pair.source.scene_id = source_room.scene_id + "-src";
  pair.reference.scene_id = reference_room.scene_id + "-ref";
  std::map<std::int32_t, std::vector<Eigen::Vector3f>> shared;
  for (const auto& o : source_room.objects) {
    SceneObject so = o;
    so.points.xyz.clear();
    for (const auto& p : o.points.xyz) {
      if (p.x() >= src_max) continue;
      so.points.xyz.push_back(TransformPoint(src_pose, p));
      if (p.x() >= ref_min) shared[o.id].push_back(so.points.xyz.back());
    }
    if (static_cast<int>(so.points.size()) >= c.min_object_points) pair.source.objects.push_back(std::move(so));
  }
  for (const auto& o : reference_room.objects) {
    SceneObject ro = o;
    ro.points.xyz.clear();
    for (const auto& p : o.points.xyz)
      if (p.x() >= ref_min) ro.points.xyz.push_back(TransformPoint(ref_pose, p));
    if (static_cast<int>(ro.points.size()) < c.min_object_points) continue;
    if (pair.source.FindObject(o.id) != nullptr) {
      pair.anchors.emplace_back(o.id, o.id);
      const auto& pts = shared[o.id];
      pair.overlap_source_points.insert(pair.overlap_source_points.end(), pts.begin(), pts.end());
    }
    pair.reference.objects.push_back(std::move(ro));
  }
  for (const auto& o : pair.source.objects)
    pair.source_cloud.xyz.insert(pair.source_cloud.xyz.end(), o.points.xyz.begin(), o.points.xyz.end());
  for (const auto& o : pair.reference.objects)
    pair.reference_cloud.xyz.insert(pair.reference_cloud.xyz.end(), o.points.xyz.begin(), o.points.xyz.end());
  pair.gt = ref_pose * InverseRigidTransform(src_pose);
  return pair;
}

}  // namespace sgalign

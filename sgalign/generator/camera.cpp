#include "sgalign/generator/camera.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace sgalign::generator {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

}  // namespace

DepthBuffer::DepthBuffer(const std::vector<Eigen::Vector3f>& points, std::size_t chunk_size)
    : points_(points) {
  chunk_size = std::max<std::size_t>(1, chunk_size);
  for (std::size_t b = 0; b < points.size(); b += chunk_size) {
    Chunk c;
    c.begin = b;
    c.end = std::min(points.size(), b + chunk_size);
    for (std::size_t i = c.begin; i < c.end; ++i) c.bounds.extend(points[i]);
    chunks_.push_back(c);
  }
}

std::size_t DepthBuffer::MarkVisible(const Eigen::Isometry3f& camera_to_world,
                                     const PinholeCamera& camera, const DepthTestParams& params,
                                     std::vector<std::uint8_t>& visible, std::uint64_t frame_seed) {
  const int w = camera.width;
  const int h = camera.height;
  depth_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h),
                std::numeric_limits<float>::infinity());
  if (visible.size() != points_.size()) visible.resize(points_.size(), 0);
  candidates_.clear();
  pixel_.clear();
  z_.clear();
  const Eigen::Isometry3f world_to_camera = camera_to_world.inverse();
  const Eigen::Matrix3f r = world_to_camera.linear();
  const Eigen::Vector3f t = world_to_camera.translation();
  // Frustum side planes in the camera frame (normals pointing inwards), widened by the largest
  // splat so that points just outside the image still occlude.
  const float margin = static_cast<float>(params.max_splat_radius) + 1.0F;
  const float lx = (camera.cx + margin) / camera.fx;
  const float rx = (static_cast<float>(w) - 1.0F - camera.cx + margin) / camera.fx;
  const float ty = (camera.cy + margin) / camera.fy;
  const float by = (static_cast<float>(h) - 1.0F - camera.cy + margin) / camera.fy;
  const std::array<Eigen::Vector3f, 4> planes = {
      Eigen::Vector3f(1.0F, 0.0F, lx), Eigen::Vector3f(-1.0F, 0.0F, rx),
      Eigen::Vector3f(0.0F, 1.0F, ty), Eigen::Vector3f(0.0F, -1.0F, by)};
  for (const Chunk& chunk : chunks_) {
    // Cull the chunk when all 8 corners are outside one plane (or beyond near/far).
    std::array<Eigen::Vector3f, 8> corners;
    for (int k = 0; k < 8; ++k) {
      corners[static_cast<std::size_t>(k)] =
          r * chunk.bounds.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k)) + t;
    }
    bool culled = false;
    for (const Eigen::Vector3f& n : planes) {
      bool all_out = true;
      for (const auto& c : corners) all_out = all_out && n.dot(c) < 0.0F;
      if (all_out) {
        culled = true;
        break;
      }
    }
    if (!culled) {
      bool all_near = true;
      bool all_far = true;
      for (const auto& c : corners) {
        all_near = all_near && c.z() < camera.near_plane;
        all_far = all_far && c.z() > camera.far_plane;
      }
      culled = all_near || all_far;
    }
    if (culled) continue;
    for (std::size_t i = chunk.begin; i < chunk.end; ++i) {
      const Eigen::Vector3f pc = r * points_[i] + t;
      const float z = pc.z();
      if (z < camera.near_plane || z > camera.far_plane) continue;
      const float inv = 1.0F / z;
      const float u = camera.fx * pc.x() * inv + camera.cx;
      const float v = camera.fy * pc.y() * inv + camera.cy;
      const int rad = std::min(params.max_splat_radius, static_cast<int>(camera.fx * params.point_radius * inv));
      if (u < -0.5F - static_cast<float>(rad) || v < -0.5F - static_cast<float>(rad) ||
          u >= static_cast<float>(w) - 0.5F + static_cast<float>(rad) ||
          v >= static_cast<float>(h) - 0.5F + static_cast<float>(rad)) {
        continue;
      }
      const int ui = static_cast<int>(std::floor(u + 0.5F));
      const int vi = static_cast<int>(std::floor(v + 0.5F));
      if (ui >= 0 && vi >= 0 && ui < w && vi < h) {
        candidates_.push_back(static_cast<std::uint32_t>(i));
        pixel_.push_back(vi * w + ui);
        z_.push_back(z);
      }
      const int u0 = std::max(0, ui - rad);
      const int u1 = std::min(w - 1, ui + rad);
      const int v0 = std::max(0, vi - rad);
      const int v1 = std::min(h - 1, vi + rad);
      for (int vv = v0; vv <= v1; ++vv) {
        float* row = depth_.data() + static_cast<std::ptrdiff_t>(vv) * w;
        for (int uu = u0; uu <= u1; ++uu) row[uu] = std::min(row[uu], z);
      }
    }
  }
  // Depth test of the points that project into the image, then the capture draw.
  const float span = std::max(1e-3F, camera.far_plane - params.full_capture_depth);
  std::size_t added = 0;
  for (std::size_t k = 0; k < candidates_.size(); ++k) {
    const float z = z_[k];
    const float tol = params.depth_tolerance + params.relative_tolerance * z;
    if (z <= depth_[static_cast<std::size_t>(pixel_[k])] + tol) {
      if (z > params.full_capture_depth) {
        const float p = 1.0F - (1.0F - params.far_capture_probability) * (z - params.full_capture_depth) / span;
        // A hash of (frame, point) as the draw: independent of the order of evaluation.
        std::uint64_t draw = frame_seed ^ (0x9E3779B97F4A7C15ULL * (std::uint64_t{candidates_[k]} + 1));
        draw = (draw ^ (draw >> 30)) * 0xBF58476D1CE4E5B9ULL;
        draw = (draw ^ (draw >> 27)) * 0x94D049BB133111EBULL;
        draw ^= draw >> 31;
        if (static_cast<float>(draw >> 40) * 0x1.0p-24F >= p) continue;
      }
      std::uint8_t& flag = visible[candidates_[k]];
      if (!flag) ++added;
      flag = 1;
    }
  }
  return added;
}

std::vector<std::uint8_t> VisibleMask(const std::vector<Eigen::Vector3f>& points,
                                      const Eigen::Isometry3f& camera_to_world,
                                      const PinholeCamera& camera, const DepthTestParams& params) {
  DepthBuffer buffer(points);
  std::vector<std::uint8_t> visible(points.size(), 0);
  buffer.MarkVisible(camera_to_world, camera, params, visible);
  return visible;
}

Eigen::Isometry3f LookingAlong(const Eigen::Vector3f& position, float yaw, float pitch, float roll) {
  // Forward in the world from yaw (about z) and pitch (positive looks up).
  const Eigen::Vector3f forward(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                                std::sin(pitch));
  const Eigen::Vector3f right = forward.cross(Eigen::Vector3f::UnitZ()).normalized();
  const Eigen::Vector3f down = forward.cross(right).normalized();
  Eigen::Matrix3f rot;
  rot.col(0) = right;
  rot.col(1) = down;
  rot.col(2) = forward;
  rot = rot * Eigen::AngleAxisf(roll, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = rot;
  pose.translation() = position;
  return pose;
}

std::vector<Eigen::Isometry3f> GenerateTrajectory(const Room& room, const TrajectoryParams& params,
                                                  Rng& rng) {
  const float w = room.width;
  const float d = room.depth;
  const Eigen::Vector2f center(0.5F * w, 0.5F * d);
  const float c = std::min(params.wall_clearance, 0.3F * std::min(w, d));
  // Path radii: an ellipse inside the free band, its size varying along the walk.
  const float ax = std::max(0.15F, 0.5F * w - c);
  const float ay = std::max(0.15F, 0.5F * d - c);
  const float scale0 = rng.UniformF(0.35F, 0.75F);
  const bool narrow = std::min(w, d) < 2.3F;
  // Tall obstacles the walker goes around.
  std::vector<Eigen::AlignedBox3f> tall;
  for (const PlacedObject& o : room.objects) {
    if (IsStructural(o.label) || o.label == Label::kDoor || o.label == Label::kWindow) continue;
    const Eigen::AlignedBox3f b = o.WorldBounds();
    if (b.max().z() > 1.25F && b.min().z() < 1.0F) tall.push_back(b);
  }
  auto free_at = [&](const Eigen::Vector2f& p) {
    for (const auto& b : tall) {
      if (p.x() > b.min().x() - 0.25F && p.x() < b.max().x() + 0.25F && p.y() > b.min().y() - 0.25F &&
          p.y() < b.max().y() + 0.25F) {
        return false;
      }
    }
    return true;
  };
  // Start angle: towards the entrance (the viewpoint).
  const Eigen::Vector2f entry = room.viewpoint.translation().head<2>() - center;
  float theta = std::atan2(entry.y() / std::max(ay, 1e-3F), entry.x() / std::max(ax, 1e-3F));
  const float dir = rng.Bernoulli(0.5) ? 1.0F : -1.0F;
  const float mean_r = 0.5F * (ax + ay) * scale0;
  // At least min_frames frames: small rooms are walked slowly and looked around in more.
  const float dtheta = params.step / std::max(0.3F, mean_r);
  const float length_factor = rng.UniformF(0.55F, 1.45F);
  const float total_angle = std::max(2.0F * kPi * params.loops * length_factor,
                                     static_cast<float>(params.min_frames) * length_factor * dtheta);
  const float sweep_amp = rng.UniformF(0.9F, 1.8F);
  const float sweep_period = rng.UniformF(14.0F, 26.0F);  // frames
  const float sweep_phase = rng.UniformF(0.0F, 2.0F * kPi);
  const float pitch0 = -rng.UniformF(0.18F, 0.5F);
  const float height0 = rng.UniformF(params.min_height, params.max_height);
  std::vector<Eigen::Isometry3f> poses;
  float travelled = 0.0F;
  float s = 0.0F;  // corridor coordinate
  Eigen::Vector2f prev = center;
  const int max_frames = 1200;
  for (int frame = 0; frame < max_frames; ++frame) {
    Eigen::Vector2f p;
    float look_yaw = 0.0F;
    const float f = static_cast<float>(frame);
    if (narrow) {
      // Back and forth along the long axis, looking along it and at the walls.
      const bool along_x = w >= d;
      const float len = std::max(0.2F, (along_x ? w : d) - 2.0F * c);
      const float pos = std::fmod(s, 2.0F * len);
      const float x = pos < len ? pos : 2.0F * len - pos;
      const float fwd = pos < len ? 1.0F : -1.0F;
      const float across = (along_x ? d : w) * 0.5F + 0.12F * std::sin(0.05F * f);
      p = along_x ? Eigen::Vector2f(c + x, across) : Eigen::Vector2f(across, c + x);
      const float heading = along_x ? (fwd > 0 ? 0.0F : kPi) : (fwd > 0 ? 0.5F * kPi : -0.5F * kPi);
      look_yaw = heading + 1.3F * sweep_amp * std::sin(2.0F * kPi * f / sweep_period + sweep_phase);
      s += params.step;
      travelled += params.step;
      if (travelled > (2.2F * len * params.loops + 1.0F) * length_factor &&
          static_cast<float>(frame) >= static_cast<float>(params.min_frames) * length_factor) {
        break;
      }
    } else {
      const float wobble = 1.0F + 0.35F * std::sin(0.45F * theta + sweep_phase);
      const float scale = std::clamp(scale0 * wobble, 0.2F, 1.0F);
      p = center + Eigen::Vector2f(ax * scale * std::cos(theta), ay * scale * std::sin(theta));
      const Eigen::Vector2f to_center = center - p;
      // Look inwards and around: sweep the yaw about the direction to the centre.
      look_yaw = std::atan2(to_center.y(), to_center.x()) +
                 sweep_amp * std::sin(2.0F * kPi * f / sweep_period + sweep_phase);
      theta += dir * dtheta;
      travelled += dtheta;
      if (travelled > total_angle) break;
    }
    // Walk around tall furniture: step back towards the centre until free.
    for (int k = 0; k < 10 && !free_at(p); ++k) p += 0.12F * (center - p);
    if (frame > 0) p = prev + 0.7F * (p - prev);  // smooth
    prev = p;
    const float height = std::clamp(height0 + 0.03F * std::sin(0.4F * f) + static_cast<float>(rng.Normal(0.0, 0.004)),
                                    params.min_height, params.max_height);
    const float pitch = pitch0 + 0.3F * std::sin(2.0F * kPi * f / (1.7F * sweep_period) + 1.3F * sweep_phase);
    const float roll = static_cast<float>(rng.Normal(0.0, 0.02));
    poses.push_back(LookingAlong(Eigen::Vector3f(p.x(), p.y(), height), look_yaw, pitch, roll));
  }
  return poses;
}

}  // namespace sgalign::generator

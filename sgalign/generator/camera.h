// The scanning camera: pinhole intrinsics, a walk through the room (the trajectory of one scan)
// and the per-frame visibility of scan points by a real occlusion test with a depth buffer.
//
// Camera frame (OpenCV): x to the right, y down, z forward. Poses are camera-to-world.
// Visibility (benchmark.md "Sub-scenes"): every point in front of the camera is splatted into a
// z-buffer of modest resolution with a footprint that shrinks with depth; a point is visible when
// it projects inside the image, lies between the near and far planes, and is not behind the
// buffer's depth at its pixel by more than a tolerance (absolute plus a fraction of the depth).
//
// Thread-safety: DepthBuffer holds scratch memory; use one per thread. Everything else is pure.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sgalign/generator/random.h"
#include "sgalign/generator/room_layout.h"

namespace sgalign::generator {

struct PinholeCamera {
  int width = 160;
  int height = 120;
  float fx = 125.0F;  // about 65 x 51 degrees field of view, like a depth sensor
  float fy = 125.0F;
  float cx = 79.5F;
  float cy = 59.5F;
  float near_plane = 0.25F;
  float far_plane = 4.5F;
};

struct DepthTestParams {
  float point_radius = 0.022F;      // m, the surface patch a point stands for
  int max_splat_radius = 4;         // pixels
  float depth_tolerance = 0.03F;    // m
  float relative_tolerance = 0.012F;  // of the depth
  // A depth sensor captures near surfaces densely and far ones sparsely: a visible point is
  // captured in a frame with probability 1 up to full_capture_depth, falling linearly to
  // far_capture_probability at the far plane.
  float full_capture_depth = 2.0F;
  float far_capture_probability = 0.3F;
};

// The visibility test of one scan's points from many frames. Built once per scan: it groups
// consecutive points into chunks with bounding boxes, so that chunks outside a frame's frustum are
// skipped (points of one object surface are consecutive in a scan cloud). Holds a reference to
// `points`, which must outlive it, and scratch buffers reused between frames.
class DepthBuffer {
 public:
  explicit DepthBuffer(const std::vector<Eigen::Vector3f>& points, std::size_t chunk_size = 128);

  // visible[i] is set to 1 for every point visible and captured from `camera_to_world` (others
  // untouched; `visible` is resized to the point count if needed). `frame_seed` drives the
  // capture draws. Returns the number of points newly set.
  std::size_t MarkVisible(const Eigen::Isometry3f& camera_to_world, const PinholeCamera& camera,
                          const DepthTestParams& params, std::vector<std::uint8_t>& visible,
                          std::uint64_t frame_seed = 0);

 private:
  struct Chunk {
    std::size_t begin, end;
    Eigen::AlignedBox3f bounds;
  };
  const std::vector<Eigen::Vector3f>& points_;
  std::vector<Chunk> chunks_;
  std::vector<float> depth_;
  std::vector<std::int32_t> pixel_;  // per candidate point: pixel index
  std::vector<float> z_;
  std::vector<std::uint32_t> candidates_;
};

// Convenience: the visibility mask of one frame.
std::vector<std::uint8_t> VisibleMask(const std::vector<Eigen::Vector3f>& points,
                                      const Eigen::Isometry3f& camera_to_world,
                                      const PinholeCamera& camera, const DepthTestParams& params);

// Camera looking along `forward` from `position` with no roll (z up in the world).
Eigen::Isometry3f LookingAlong(const Eigen::Vector3f& position, float yaw, float pitch, float roll);

struct TrajectoryParams {
  float step = 0.09F;            // m between frames
  float min_height = 1.40F;
  float max_height = 1.60F;
  float loops = 1.3F;            // how many times the walk circles the room (on average)
  float wall_clearance = 0.55F;  // m
  int min_frames = 120;
};

// A walk through the room (room frame): a loop or back-and-forth path inside the free space,
// starting near the entrance, at 1.4-1.6 m height, looking around (sweeping yaw, pitched down).
std::vector<Eigen::Isometry3f> GenerateTrajectory(const Room& room, const TrajectoryParams& params,
                                                  Rng& rng);

}  // namespace sgalign::generator

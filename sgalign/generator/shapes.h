// Parametric shapes from primitives, and sensor-like point sampling on their surfaces.
//
// An object of the benchmark is a handful of primitives (boxes, cylinders, truncated cones,
// ellipsoids) in the object's own frame: x to the right, y to the front, z up, the base at z = 0.
// SampleSurface() draws points uniformly over the visible surfaces with a given density (points
// per square metre, like the vertices of a decimated 3RScan mesh), shades and jitters their
// colour, and adds Gaussian position noise.
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sgalign/core/scene_graph.h"
#include "sgalign/generator/random.h"

namespace sgalign::generator {

enum class PrimitiveKind : std::uint8_t { kBox, kCylinder, kFrustum, kEllipsoid };

// Box faces (bit flags); for cylinders and frusta only kBottom/kTop (the caps) and kSide apply.
enum Face : std::uint8_t {
  kXMinus = 1, kXPlus = 2, kYMinus = 4, kYPlus = 8, kBottom = 16, kTop = 32, kSide = 64,
  kAllFaces = 127,
};

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();  // in the object frame
  // Full extents in the primitive's own axes: box sides; cylinder/frustum (2 rx, 2 ry, height);
  // ellipsoid (2 rx, 2 ry, 2 rz).
  Eigen::Vector3f size = Eigen::Vector3f::Ones();
  float yaw = 0.0F;          // rotation about z, radians
  float tilt = 0.0F;         // then rotation about the primitive's x axis, radians
  float top_scale = 1.0F;    // frustum: top radius / bottom radius
  std::uint8_t faces = kAllFaces;
  Rgb color{128, 128, 128};
  float density_scale = 1.0F;  // glass and shiny surfaces get few points (0..1)
  // A closed block: points of other objects inside it are not visible to any sensor (a rug
  // hides the floor under it, a picture the wall behind it) and are removed from the scan.
  bool solid = false;

  Eigen::Matrix3f Rotation() const;
  float Area() const;  // of the sampled faces, m^2
};

struct SurfaceSample {
  Eigen::Vector3f xyz;
  Eigen::Vector3f normal;
  Rgb rgb;
};

struct SamplingParams {
  float density = 600.0F;           // points per m^2
  float position_noise = 0.005F;    // metres, std. dev. per axis
  float color_noise = 7.0F;         // per channel std. dev.
  Eigen::Vector3f light = Eigen::Vector3f(0.35F, 0.25F, 0.90F).normalized();
  float brightness = 1.0F;          // global lighting of the scan
};

// Samples the primitives (object frame) and maps them by `pose` (object -> target frame).
// Appends to `out`. The count per primitive is Area * density * density_scale, rounded at random.
void SampleSurface(const std::vector<Primitive>& parts, const Eigen::Isometry3f& pose,
                   const SamplingParams& params, Rng& rng, std::vector<SurfaceSample>& out);

// An oriented box in a target frame (for solid parts): centre, axes (columns) and half extents.
struct OrientedBox {
  Eigen::Vector3f center;
  Eigen::Matrix3f axes;
  Eigen::Vector3f half;

  bool Contains(const Eigen::Vector3f& p, float margin) const;
  Eigen::AlignedBox3f Bounds() const;
};
OrientedBox PrimitiveBox(const Primitive& part, const Eigen::Isometry3f& pose);

// Axis-aligned bounds of the primitives in the object frame.
Eigen::AlignedBox3f PartsBounds(const std::vector<Primitive>& parts);

}  // namespace sgalign::generator

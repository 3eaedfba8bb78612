#include "sgalign/generator/shapes.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sgalign::generator {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

float EllipsePerimeter(float a, float b) {
  // Ramanujan's second approximation.
  const float h = (a - b) * (a - b) / ((a + b) * (a + b) + 1e-12F);
  return kPi * (a + b) * (1.0F + 3.0F * h / (10.0F + std::sqrt(4.0F - 3.0F * h)));
}

float EllipsoidArea(float a, float b, float c) {
  // Knud Thomsen's approximation (relative error below 1.1%).
  constexpr float p = 1.6075F;
  const float ap = std::pow(a, p);
  const float bp = std::pow(b, p);
  const float cp = std::pow(c, p);
  return 4.0F * kPi * std::pow((ap * bp + ap * cp + bp * cp) / 3.0F, 1.0F / p);
}

struct FaceSample {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  Eigen::Vector3f n = Eigen::Vector3f::UnitZ();
};

// Area of each face of a box, in Face-bit order x-, x+, y-, y+, z-, z+.
std::array<float, 6> BoxFaceAreas(const Eigen::Vector3f& s, std::uint8_t faces) {
  const std::array<float, 6> all = {s.y() * s.z(), s.y() * s.z(), s.x() * s.z(),
                                    s.x() * s.z(), s.x() * s.y(), s.x() * s.y()};
  std::array<float, 6> out{};
  for (int i = 0; i < 6; ++i) out[static_cast<std::size_t>(i)] = (faces & (1 << i)) ? all[static_cast<std::size_t>(i)] : 0.0F;
  return out;
}

FaceSample SampleBox(const Eigen::Vector3f& s, const std::array<float, 6>& areas, float total,
                     Rng& rng) {
  double x = rng.Uniform() * total;
  int face = 5;
  for (int i = 0; i < 6; ++i) {
    x -= areas[static_cast<std::size_t>(i)];
    if (x < 0) {
      face = i;
      break;
    }
  }
  const Eigen::Vector3f h = 0.5F * s;
  const float u = rng.UniformF(-1.0F, 1.0F);
  const float v = rng.UniformF(-1.0F, 1.0F);
  switch (face) {
    case 0: return {{-h.x(), u * h.y(), v * h.z()}, {-1, 0, 0}};
    case 1: return {{h.x(), u * h.y(), v * h.z()}, {1, 0, 0}};
    case 2: return {{u * h.x(), -h.y(), v * h.z()}, {0, -1, 0}};
    case 3: return {{u * h.x(), h.y(), v * h.z()}, {0, 1, 0}};
    case 4: return {{u * h.x(), v * h.y(), -h.z()}, {0, 0, -1}};
    default: return {{u * h.x(), v * h.y(), h.z()}, {0, 0, 1}};
  }
}

// Cylinder or frustum around z, base at -h/2, elliptical section (rx, ry) scaled by t at the top.
struct RoundAreas {
  float side = 0, bottom = 0, top = 0;
};

RoundAreas FrustumAreas(const Primitive& p) {
  const float rx = 0.5F * p.size.x();
  const float ry = 0.5F * p.size.y();
  const float h = p.size.z();
  const float t = p.kind == PrimitiveKind::kCylinder ? 1.0F : p.top_scale;
  RoundAreas a;
  const float r_mean = 0.5F * (rx + ry);
  if (p.faces & kSide) {
    const float slant = std::sqrt(h * h + (r_mean * (1.0F - t)) * (r_mean * (1.0F - t)));
    a.side = 0.5F * (EllipsePerimeter(rx, ry) + EllipsePerimeter(rx * t, ry * t)) * slant;
  }
  if (p.faces & kBottom) a.bottom = kPi * rx * ry;
  if (p.faces & kTop) a.top = kPi * rx * ry * t * t;
  return a;
}

FaceSample SampleFrustum(const Primitive& p, const RoundAreas& a, Rng& rng) {
  const float rx = 0.5F * p.size.x();
  const float ry = 0.5F * p.size.y();
  const float h = p.size.z();
  const float t = p.kind == PrimitiveKind::kCylinder ? 1.0F : p.top_scale;
  const double total = a.side + a.bottom + a.top;
  const double x = rng.Uniform() * total;
  const float phi = rng.UniformF(0.0F, 2.0F * kPi);
  const float c = std::cos(phi);
  const float s = std::sin(phi);
  if (x < a.side) {
    // Height fraction with density proportional to the local radius (uniform on the lateral
    // surface): invert the linear radius profile.
    float f = static_cast<float>(rng.Uniform());
    if (std::abs(1.0F - t) > 1e-3F) {
      const float r0 = 1.0F;
      const float r1 = t;
      f = (std::sqrt(r0 * r0 + f * (r1 * r1 - r0 * r0)) - r0) / (r1 - r0);
    }
    const float scale = 1.0F + (t - 1.0F) * f;
    const Eigen::Vector3f pos(rx * scale * c, ry * scale * s, -0.5F * h + f * h);
    const float dr = 0.5F * (rx + ry) * (1.0F - t);
    Eigen::Vector3f n(c / std::max(rx, 1e-6F), s / std::max(ry, 1e-6F), dr / std::max(h, 1e-6F));
    return {pos, n.normalized()};
  }
  const float r = std::sqrt(static_cast<float>(rng.Uniform()));
  if (x < a.side + a.bottom) return {{rx * r * c, ry * r * s, -0.5F * h}, {0, 0, -1}};
  return {{rx * t * r * c, ry * t * r * s, 0.5F * h}, {0, 0, 1}};
}

FaceSample SampleEllipsoid(const Primitive& p, Rng& rng) {
  const Eigen::Vector3f radii = 0.5F * p.size;
  const Eigen::Vector3f inv(1.0F / radii.x(), 1.0F / radii.y(), 1.0F / radii.z());
  const float max_inv = inv.maxCoeff();
  // Uniform on the sphere mapped by diag(radii); rejection by the area element |D^-1 n| makes the
  // density uniform on the ellipsoid.
  for (int attempt = 0; attempt < 64; ++attempt) {
    const float z = rng.UniformF(-1.0F, 1.0F);
    const float phi = rng.UniformF(0.0F, 2.0F * kPi);
    const float r = std::sqrt(std::max(0.0F, 1.0F - z * z));
    const Eigen::Vector3f n(r * std::cos(phi), r * std::sin(phi), z);
    const float w = n.cwiseProduct(inv).norm() / max_inv;
    if (rng.Uniform() < w || attempt == 63) {
      const Eigen::Vector3f pos = n.cwiseProduct(radii);
      if (pos.z() < 0.0F && !(p.faces & kBottom)) continue;
      return {pos, n.cwiseProduct(inv).normalized()};
    }
  }
  return {Eigen::Vector3f(0, 0, radii.z()), Eigen::Vector3f::UnitZ()};
}

std::uint8_t ClampByte(float v) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

}  // namespace

Eigen::Matrix3f Primitive::Rotation() const {
  return (Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()) *
          Eigen::AngleAxisf(tilt, Eigen::Vector3f::UnitX()))
      .toRotationMatrix();
}

float Primitive::Area() const {
  switch (kind) {
    case PrimitiveKind::kBox: {
      float total = 0;
      for (float a : BoxFaceAreas(size, faces)) total += a;
      return total;
    }
    case PrimitiveKind::kCylinder:
    case PrimitiveKind::kFrustum: {
      const RoundAreas a = FrustumAreas(*this);
      return a.side + a.bottom + a.top;
    }
    case PrimitiveKind::kEllipsoid: {
      const float full = EllipsoidArea(0.5F * size.x(), 0.5F * size.y(), 0.5F * size.z());
      return (faces & kBottom) ? full : 0.5F * full;
    }
  }
  return 0.0F;
}

void SampleSurface(const std::vector<Primitive>& parts, const Eigen::Isometry3f& pose,
                   const SamplingParams& params, Rng& rng, std::vector<SurfaceSample>& out) {
  for (const Primitive& part : parts) {
    const float area = part.Area();
    const int count = rng.StochasticRound(static_cast<double>(area) * params.density *
                                          part.density_scale);
    if (count <= 0) continue;
    const Eigen::Matrix3f rot = pose.linear() * part.Rotation();
    const Eigen::Vector3f offset = pose * part.center;
    const auto box_areas = BoxFaceAreas(part.size, part.faces);
    const RoundAreas round_areas = part.kind == PrimitiveKind::kBox ||
                                           part.kind == PrimitiveKind::kEllipsoid
                                       ? RoundAreas{}
                                       : FrustumAreas(part);
    // Per-object colour variation is in the design; here only lighting and sensor noise.
    for (int i = 0; i < count; ++i) {
      FaceSample fs;
      switch (part.kind) {
        case PrimitiveKind::kBox: fs = SampleBox(part.size, box_areas, area, rng); break;
        case PrimitiveKind::kCylinder:
        case PrimitiveKind::kFrustum: fs = SampleFrustum(part, round_areas, rng); break;
        case PrimitiveKind::kEllipsoid: fs = SampleEllipsoid(part, rng); break;
      }
      SurfaceSample s;
      const Eigen::Vector3f noise(static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
                                  static_cast<float>(rng.Normal()));
      s.xyz = offset + rot * fs.p + params.position_noise * noise;
      s.normal = rot * fs.n;
      const float shade =
          params.brightness * (0.72F + 0.28F * std::max(0.0F, s.normal.dot(params.light)));
      for (int c = 0; c < 3; ++c) {
        s.rgb[static_cast<std::size_t>(c)] = ClampByte(
            part.color[static_cast<std::size_t>(c)] * shade +
            params.color_noise * static_cast<float>(rng.Normal()));
      }
      out.push_back(s);
    }
  }
}

bool OrientedBox::Contains(const Eigen::Vector3f& p, float margin) const {
  const Eigen::Vector3f local = axes.transpose() * (p - center);
  return std::abs(local.x()) <= half.x() + margin && std::abs(local.y()) <= half.y() + margin &&
         std::abs(local.z()) <= half.z() + margin;
}

Eigen::AlignedBox3f OrientedBox::Bounds() const {
  const Eigen::Vector3f extent = axes.cwiseAbs() * half;
  return {center - extent, center + extent};
}

OrientedBox PrimitiveBox(const Primitive& part, const Eigen::Isometry3f& pose) {
  OrientedBox box;
  box.center = pose * part.center;
  box.axes = pose.linear() * part.Rotation();
  box.half = 0.5F * part.size;
  return box;
}

Eigen::AlignedBox3f PartsBounds(const std::vector<Primitive>& parts) {
  Eigen::AlignedBox3f bounds;
  for (const Primitive& part : parts) {
    bounds.extend(PrimitiveBox(part, Eigen::Isometry3f::Identity()).Bounds());
  }
  return bounds;
}

}  // namespace sgalign::generator

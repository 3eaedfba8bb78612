#include "sgalign/generator/object_designs.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <utility>

namespace sgalign::generator {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

struct WeightedWord {
  const char* word;
  double weight;
};

std::string Pick(Rng& rng, std::initializer_list<WeightedWord> words) {
  std::vector<double> weights;
  weights.reserve(words.size());
  for (const auto& w : words) weights.push_back(w.weight);
  return (words.begin() + static_cast<std::ptrdiff_t>(rng.Weighted(weights)))->word;
}

// The design's colour: the word's RGB with a per-design variation (copies share it).
Rgb Tint(const std::string& word, Rng& rng, float spread = 14.0F) {
  const Rgb base = ColorByName(word).rgb;
  Rgb out;
  const float common = static_cast<float>(rng.Normal(0.0, spread * 0.6));
  for (std::size_t c = 0; c < 3; ++c) {
    const float v = base[c] + common + static_cast<float>(rng.Normal(0.0, spread * 0.4));
    out[c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
  }
  return out;
}

Rgb Shade(const Rgb& rgb, float factor) {
  Rgb out;
  for (std::size_t c = 0; c < 3; ++c) {
    out[c] = static_cast<std::uint8_t>(std::clamp(std::lround(rgb[c] * factor), 0L, 255L));
  }
  return out;
}

class Parts {
 public:
  explicit Parts(std::vector<Primitive>& parts) : parts_(parts) {}

  // A box whose base is at z0, centred at (x, y) in the horizontal plane.
  Primitive& Box(float x, float y, float z0, float sx, float sy, float sz, const Rgb& color,
                 std::uint8_t faces = kAllFaces, bool solid = false) {
    Primitive p;
    p.kind = PrimitiveKind::kBox;
    p.center = {x, y, z0 + 0.5F * sz};
    p.size = {sx, sy, sz};
    p.color = color;
    p.faces = faces;
    p.solid = solid;
    parts_.push_back(p);
    return parts_.back();
  }
  Primitive& Cylinder(float x, float y, float z0, float rx, float ry, float h, const Rgb& color,
                      std::uint8_t faces = kSide | kTop) {
    Primitive p;
    p.kind = PrimitiveKind::kCylinder;
    p.center = {x, y, z0 + 0.5F * h};
    p.size = {2 * rx, 2 * ry, h};
    p.color = color;
    p.faces = faces;
    parts_.push_back(p);
    return parts_.back();
  }
  Primitive& Frustum(float x, float y, float z0, float r_bottom, float r_top, float h,
                     const Rgb& color, std::uint8_t faces = kSide) {
    Primitive& p = Cylinder(x, y, z0, r_bottom, r_bottom, h, color, faces);
    p.kind = PrimitiveKind::kFrustum;
    p.top_scale = r_top / std::max(r_bottom, 1e-4F);
    return p;
  }
  Primitive& Ellipsoid(float x, float y, float z0, float sx, float sy, float sz, const Rgb& color,
                       std::uint8_t faces = kAllFaces) {
    Primitive p;
    p.kind = PrimitiveKind::kEllipsoid;
    p.center = {x, y, z0 + 0.5F * sz};
    p.size = {sx, sy, sz};
    p.color = color;
    p.faces = faces;
    parts_.push_back(p);
    return parts_.back();
  }

 private:
  std::vector<Primitive>& parts_;
};

constexpr std::uint8_t kNoBottom = kAllFaces & ~kBottom;
constexpr std::uint8_t kNoBack = kAllFaces & ~kYMinus & ~kBottom;  // against a wall, on the floor

void FourLegs(Parts& b, float w, float d, float inset, float leg, float h, const Rgb& c,
              bool round) {
  for (int i = 0; i < 4; ++i) {
    const float x = (i % 2 == 0 ? -1.0F : 1.0F) * (0.5F * w - inset);
    const float y = (i < 2 ? -1.0F : 1.0F) * (0.5F * d - inset);
    if (round) {
      b.Cylinder(x, y, 0.0F, 0.5F * leg, 0.5F * leg, h, c, kSide);
    } else {
      b.Box(x, y, 0.0F, leg, leg, h, c, kNoBottom & ~kTop);
    }
  }
}

// ---- seating -----------------------------------------------------------------------------

void BuildChair(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  const int variant = req.variant >= 0 ? req.variant : static_cast<int>(rng.Weighted(std::array<double, 3>{0.55, 0.35, 0.10}));
  if (variant == 1) {  // office chair: seat, back, post, star base, optional arms
    d.truth.lexical = "office";
    d.truth.color = Pick(rng, {{"black", 6}, {"grey", 2}, {"blue", 1}, {"red", 0.5}});
    d.truth.material = Pick(rng, {{"fabric", 3}, {"leather", 2}, {"plastic", 1}});
    d.truth.shape = "rectangular";
    d.truth.texture = "plain";
    const Rgb c = Tint(d.truth.color, rng);
    const Rgb metal = Tint("silver", rng);
    d.truth.color2 = "silver";
    const float w = rng.UniformF(0.46F, 0.54F);
    const float depth = rng.UniformF(0.44F, 0.52F);
    const float seat_h = rng.UniformF(0.44F, 0.52F);
    const float back_h = rng.UniformF(0.42F, 0.62F);
    b.Box(0, 0.02F, seat_h - 0.08F, w, depth, 0.08F, c);
    b.Box(0, -0.5F * depth + 0.02F, seat_h + 0.04F, w * 0.92F, 0.07F, back_h, c).tilt = -0.12F;
    b.Cylinder(0, 0, 0.1F, 0.025F, 0.025F, seat_h - 0.18F, metal, kSide);
    for (int k = 0; k < 5; ++k) {
      Primitive& leg = b.Box(0, 0, 0.04F, 0.05F, 0.30F, 0.04F, metal);
      const float a = 2.0F * kPi * static_cast<float>(k) / 5.0F;
      leg.yaw = a;
      leg.center = Eigen::Vector3f(-0.15F * std::sin(a), 0.15F * std::cos(a), 0.06F);
    }
    if (rng.Bernoulli(0.6)) {
      for (float sx : {-1.0F, 1.0F}) {
        b.Box(sx * (0.5F * w + 0.03F), 0.0F, seat_h + 0.12F, 0.05F, depth * 0.7F, 0.04F, c);
        b.Box(sx * (0.5F * w + 0.03F), 0.0F, seat_h - 0.02F, 0.03F, 0.04F, 0.14F, metal);
      }
    }
    return;
  }
  if (variant == 2) {  // stool-like bar chair with a low back
    d.truth.lexical = "bar";
  } else {
    d.truth.lexical = "dining";
  }
  d.truth.color = Pick(rng, {{"brown", 4}, {"white", 2.5}, {"black", 2.5}, {"grey", 1}, {"beige", 0.7}, {"green", 0.3}, {"red", 0.3}});
  d.truth.material = Pick(rng, {{"wooden", 5}, {"plastic", 2}, {"metal", 1.5}, {"fabric", 1}});
  d.truth.shape = "rectangular";
  d.truth.texture = d.truth.material == "wooden" ? "wooden" : "plain";
  const Rgb c = Tint(d.truth.color, rng);
  const bool metal_legs = rng.Bernoulli(0.35);
  const Rgb leg_c = metal_legs ? Tint("silver", rng) : Shade(c, 0.9F);
  if (metal_legs) d.truth.color2 = "silver";
  const float w = rng.UniformF(0.40F, 0.50F);
  const float depth = rng.UniformF(0.40F, 0.50F);
  const float seat_h = variant == 2 ? rng.UniformF(0.62F, 0.75F) : rng.UniformF(0.43F, 0.48F);
  const float back_h = variant == 2 ? rng.UniformF(0.18F, 0.3F) : rng.UniformF(0.35F, 0.50F);
  const float seat_t = rng.UniformF(0.03F, 0.06F);
  const float leg = rng.UniformF(0.025F, 0.045F);
  b.Box(0, 0, seat_h - seat_t, w, depth, seat_t, c);
  const bool slatted = rng.Bernoulli(0.35);
  if (slatted) {
    b.Box(0, -0.5F * depth + 0.015F, seat_h + back_h - 0.08F, w, 0.025F, 0.08F, c);
    for (int k = 0; k < 3; ++k) {
      b.Box(-0.25F * w + 0.25F * w * static_cast<float>(k), -0.5F * depth + 0.015F, seat_h, 0.04F,
            0.02F, back_h - 0.08F, c);
    }
  } else {
    b.Box(0, -0.5F * depth + 0.015F, seat_h, w, 0.03F, back_h, c);
  }
  FourLegs(b, w, depth, 0.03F, leg, seat_h - seat_t, leg_c, metal_legs);
}

void BuildArmchair(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"armchair", 3}, {"lounge", 1}});
  d.truth.color = Pick(rng, {{"grey", 3}, {"beige", 2}, {"brown", 2}, {"blue", 1}, {"green", 1}, {"red", 0.7}, {"black", 1}});
  d.truth.material = Pick(rng, {{"fabric", 4}, {"leather", 2}});
  d.truth.texture = Pick(rng, {{"plain", 3}, {"soft", 2}, {"patterned", 0.7}});
  d.truth.shape = "rectangular";
  const Rgb c = Tint(d.truth.color, rng);
  const float w = rng.UniformF(0.70F, 0.92F);
  const float depth = rng.UniformF(0.72F, 0.90F);
  const float seat_h = rng.UniformF(0.38F, 0.45F);
  const float h = rng.UniformF(0.75F, 0.98F);
  const float arm = rng.UniformF(0.10F, 0.18F);
  b.Box(0, 0, 0.08F, w, depth, seat_h - 0.08F, c, kNoBottom, true);
  b.Box(0, -0.5F * depth + 0.09F, seat_h, w, 0.18F, h - seat_h, c, kAllFaces, true);
  for (float sx : {-1.0F, 1.0F}) {
    b.Box(sx * (0.5F * w - 0.5F * arm), 0.05F, seat_h, arm, depth - 0.1F, rng.UniformF(0.16F, 0.24F), c, kAllFaces, true);
  }
  FourLegs(b, w, depth, 0.05F, 0.04F, 0.08F, Tint("brown", rng), false);
  d.surfaces.push_back({{0.0F, 0.08F}, {0.5F * w - arm, 0.5F * depth - 0.2F}, seat_h, 0.5F, true});
}

void BuildStool(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"bar", 1}, {"kitchen", 1}, {"foot", 0.5}});
  d.truth.color = Pick(rng, {{"brown", 3}, {"black", 2}, {"white", 2}, {"silver", 1}, {"red", 0.5}});
  d.truth.material = Pick(rng, {{"wooden", 3}, {"metal", 2}, {"plastic", 1}});
  d.truth.shape = "round";
  d.truth.texture = "plain";
  const Rgb c = Tint(d.truth.color, rng);
  const float r = rng.UniformF(0.14F, 0.20F);
  const float h = rng.UniformF(0.42F, 0.76F);
  b.Cylinder(0, 0, h - 0.04F, r, r, 0.04F, c, kSide | kTop | kBottom);
  for (int k = 0; k < 4; ++k) {
    const float a = kPi * 0.25F + 0.5F * kPi * static_cast<float>(k);
    b.Cylinder(0.75F * r * std::cos(a), 0.75F * r * std::sin(a), 0, 0.015F, 0.015F, h - 0.04F, Shade(c, 0.85F), kSide);
  }
}

void BuildSofa(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"couch", 2}, {"corner", 0.4}, {"sleeper", 0.3}, {"loveseat", 0.8}});
  d.truth.color = Pick(rng, {{"grey", 4}, {"beige", 2}, {"brown", 2}, {"blue", 1.2}, {"black", 1.5}, {"green", 0.7}, {"red", 0.5}, {"white", 1}});
  d.truth.material = Pick(rng, {{"fabric", 5}, {"leather", 2}});
  d.truth.texture = Pick(rng, {{"soft", 3}, {"plain", 2}, {"patterned", 0.5}});
  d.truth.shape = Pick(rng, {{"rectangular", 4}, {"L-shaped", 0.6}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = rng.UniformF(1.5F, 2.4F);
  const float depth = rng.UniformF(0.82F, 0.98F);
  const float seat_h = rng.UniformF(0.40F, 0.46F);
  const float h = rng.UniformF(0.72F, 0.92F);
  const float arm = rng.UniformF(0.12F, 0.24F);
  b.Box(0, 0.02F, 0.06F, w, depth - 0.04F, seat_h - 0.18F, c, kNoBottom, true);
  const int cushions = w > 1.9F ? 3 : 2;
  const float cw = (w - 2 * arm) / static_cast<float>(cushions);
  for (int k = 0; k < cushions; ++k) {
    b.Box(-0.5F * w + arm + cw * (static_cast<float>(k) + 0.5F), 0.08F, seat_h - 0.12F, cw - 0.01F,
          depth - 0.24F, 0.12F, Shade(c, 1.03F), kAllFaces & ~kBottom, true);
  }
  b.Box(0, -0.5F * depth + 0.1F, seat_h - 0.12F, w, 0.2F, h - seat_h + 0.12F, c, kAllFaces & ~kBottom, true);
  for (float sx : {-1.0F, 1.0F}) {
    b.Box(sx * (0.5F * w - 0.5F * arm), 0.02F, 0.06F, arm, depth - 0.04F, seat_h + rng.UniformF(0.1F, 0.2F) - 0.06F, c, kNoBottom, true);
  }
  FourLegs(b, w, depth, 0.06F, 0.04F, 0.06F, Tint("black", rng), false);
  d.surfaces.push_back({{0.0F, 0.08F}, {0.5F * w - arm - 0.05F, 0.5F * (depth - 0.24F) - 0.05F}, seat_h, 0.6F, true});
  d.movable = false;
}

void BuildBed(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  const bool dbl = rng.Bernoulli(0.6);
  d.truth.lexical = dbl ? "double" : "single";
  d.truth.color = Pick(rng, {{"white", 4}, {"brown", 2.5}, {"grey", 1.5}, {"beige", 1}, {"black", 0.6}, {"blue", 0.4}});
  d.truth.material = Pick(rng, {{"wooden", 3}, {"fabric", 2}, {"metal", 0.7}});
  d.truth.texture = Pick(rng, {{"soft", 3}, {"plain", 2}});
  d.truth.shape = "rectangular";
  const float w = dbl ? rng.UniformF(1.40F, 1.85F) : rng.UniformF(0.90F, 1.05F);
  const float len = rng.UniformF(1.95F, 2.12F);
  const float frame_h = rng.UniformF(0.25F, 0.38F);
  const float mattress = rng.UniformF(0.18F, 0.26F);
  const Rgb frame_c = Tint(Pick(rng, {{"brown", 3}, {"white", 2}, {"black", 1}, {"grey", 1}}), rng);
  const Rgb sheet_c = Tint(d.truth.color, rng);
  b.Box(0, 0, 0, w + 0.06F, len + 0.06F, frame_h, frame_c, kNoBottom, true);
  b.Box(0, 0, frame_h, w, len, mattress, sheet_c, kNoBottom, true);
  const float head_h = rng.UniformF(0.85F, 1.25F);
  b.Box(0, -0.5F * len - 0.04F, 0, w + 0.1F, 0.06F, head_h, frame_c, kNoBottom, true);
  if (rng.Bernoulli(0.3)) b.Box(0, 0.5F * len + 0.04F, 0, w + 0.1F, 0.05F, frame_h + 0.2F, frame_c, kNoBottom, true);
  d.surfaces.push_back({{0.0F, -0.05F}, {0.5F * w - 0.08F, 0.5F * len - 0.15F}, frame_h + mattress, 1.0F, true});
  d.movable = false;
}

// ---- tables and storage --------------------------------------------------------------------

void BuildTable(ObjectDesign& d, const DesignRequest& req, Rng& rng, bool desk) {
  Parts b(d.parts);
  d.truth.color = Pick(rng, {{"brown", 5}, {"white", 3}, {"black", 1.5}, {"grey", 1}, {"beige", 0.6}});
  d.truth.material = Pick(rng, {{"wooden", 6}, {"glass", 0.6}, {"metal", 1}, {"plastic", 0.8}});
  d.truth.texture = d.truth.material == "wooden" ? "wooden" : Pick(rng, {{"plain", 2}, {"shiny", 1}});
  const Rgb c = Tint(d.truth.color, rng);
  const bool metal_legs = rng.Bernoulli(0.3);
  const Rgb leg_c = metal_legs ? Tint("silver", rng) : Shade(c, 0.92F);
  if (metal_legs) d.truth.color2 = "silver";
  int variant = req.variant;
  if (variant < 0) variant = desk ? 0 : static_cast<int>(rng.Weighted(std::array<double, 4>{0.45, 0.18, 0.27, 0.10}));
  float w = 1.0F;
  float depth = 0.6F;
  float h = 0.74F;
  if (desk) {
    d.truth.lexical = Pick(rng, {{"office", 2}, {"computer", 1}, {"writing", 0.6}});
    w = rng.UniformF(1.1F, 1.7F);
    depth = rng.UniformF(0.6F, 0.8F);
    h = rng.UniformF(0.72F, 0.77F);
  } else if (variant == 0) {
    d.truth.lexical = "dining";
    w = rng.UniformF(1.1F, 1.8F);
    depth = rng.UniformF(0.7F, 0.95F);
    h = rng.UniformF(0.72F, 0.77F);
  } else if (variant == 1) {
    d.truth.lexical = "round";
    w = depth = 2.0F * rng.UniformF(0.42F, 0.6F);
    h = rng.UniformF(0.72F, 0.77F);
  } else if (variant == 2) {
    d.truth.lexical = "coffee";
    w = rng.UniformF(0.8F, 1.25F);
    depth = rng.UniformF(0.45F, 0.65F);
    h = rng.UniformF(0.36F, 0.48F);
  } else {
    d.truth.lexical = "side";
    w = depth = rng.UniformF(0.4F, 0.55F);
    h = rng.UniformF(0.5F, 0.62F);
  }
  w = std::min(w, req.max_width);
  depth = std::min(depth, req.max_depth);
  const float top = rng.UniformF(0.025F, 0.045F);
  if (variant == 1 && !desk) {
    d.truth.shape = "round";
    b.Cylinder(0, 0, h - top, 0.5F * w, 0.5F * depth, top, c, kSide | kTop | kBottom);
    b.Cylinder(0, 0, 0.03F, 0.04F, 0.04F, h - top - 0.03F, leg_c, kSide);
    b.Cylinder(0, 0, 0, 0.22F, 0.22F, 0.03F, leg_c, kSide | kTop);
    d.surfaces.push_back({{0, 0}, {0.35F * w, 0.35F * depth}, h, 1.0F, false});
    return;
  }
  d.truth.shape = rng.Bernoulli(0.8) ? "rectangular" : "square";
  b.Box(0, 0, h - top, w, depth, top, c, kAllFaces);
  FourLegs(b, w, depth, 0.05F, rng.UniformF(0.035F, 0.06F), h - top, leg_c, metal_legs && rng.Bernoulli(0.5));
  if (desk && rng.Bernoulli(0.5)) {
    const float dw = rng.UniformF(0.35F, 0.45F);
    b.Box(0.5F * w - 0.5F * dw - 0.04F, 0, h - top - 0.5F, dw, depth - 0.08F, 0.5F, Shade(c, 0.95F), kAllFaces & ~kBottom);
  }
  d.surfaces.push_back({{0, 0}, {0.5F * w - 0.04F, 0.5F * depth - 0.04F}, h, 1.0F, false});
}

void BuildCabinetBody(ObjectDesign& d, Parts& b, float w, float depth, float h, const Rgb& c,
                      int doors, float z0, bool wall_mounted, Rng& rng) {
  const std::uint8_t faces = wall_mounted ? (kAllFaces & ~kYMinus) : kNoBack;
  b.Box(0, 0, z0, w, depth, h, c, faces, true);
  const Rgb front = Shade(c, rng.UniformF(0.9F, 1.06F));
  const Rgb handle = Tint(Pick(rng, {{"silver", 3}, {"black", 1}, {"gold", 0}}), rng);
  for (int k = 0; k < doors; ++k) {
    const float dw = w / static_cast<float>(doors);
    const float x = -0.5F * w + dw * (static_cast<float>(k) + 0.5F);
    b.Box(x, 0.5F * depth + 0.009F, z0 + 0.02F, dw - 0.01F, 0.018F, h - 0.04F, front, kYPlus | kXMinus | kXPlus | kTop);
    const float hx = x + (k % 2 == 0 ? 0.35F : -0.35F) * dw;
    b.Box(hx, 0.5F * depth + 0.03F, z0 + 0.55F * h, 0.02F, 0.025F, std::min(0.12F, 0.3F * h), handle);
  }
  (void)d;
}

void BuildCabinet(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.color = Pick(rng, {{"white", 5}, {"brown", 4}, {"grey", 1.2}, {"black", 1}, {"beige", 0.6}});
  d.truth.material = Pick(rng, {{"wooden", 6}, {"metal", 1}, {"plastic", 0.6}});
  d.truth.texture = d.truth.material == "wooden" ? Pick(rng, {{"wooden", 2}, {"plain", 1}}) : "plain";
  d.truth.shape = "rectangular";
  d.truth.state = Pick(rng, {{"closed", 5}, {"open", 0.5}});
  const Rgb c = Tint(d.truth.color, rng);
  const bool tall = req.variant == 1 || (req.variant < 0 && rng.Bernoulli(0.25));
  d.truth.lexical = tall ? "tall" : Pick(rng, {{"storage", 2}, {"drawer", 1.5}, {"tv", 0.6}, {"shoe", 0.4}});
  const float w = std::min(req.max_width, tall ? rng.UniformF(0.6F, 1.0F) : rng.UniformF(0.45F, 1.3F));
  const float depth = std::min(req.max_depth, rng.UniformF(0.35F, 0.6F));
  const float h = std::min(req.max_height, tall ? rng.UniformF(1.6F, 2.0F) : rng.UniformF(0.5F, 1.1F));
  const int doors = w > 0.8F ? 2 : 1;
  BuildCabinetBody(d, b, w, depth, h, c, doors, 0.0F, false, rng);
  d.surfaces.push_back({{0, 0}, {0.5F * w - 0.04F, 0.5F * depth - 0.04F}, h, 1.2F, false});
  d.movable = !tall;
}

void BuildKitchenCabinet(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.color = Pick(rng, {{"white", 5}, {"brown", 2.5}, {"grey", 1.5}, {"beige", 0.8}, {"blue", 0.3}, {"green", 0.3}});
  d.truth.material = Pick(rng, {{"wooden", 5}, {"plastic", 1}, {"metal", 0.5}});
  d.truth.texture = Pick(rng, {{"plain", 3}, {"wooden", 2}, {"shiny", 0.6}});
  d.truth.shape = "rectangular";
  d.truth.state = "closed";
  const Rgb c = Tint(d.truth.color, rng);
  const bool wall = req.variant == 1;
  d.truth.lexical = wall ? "wall" : "base";
  const float w = std::min(req.max_width, rng.UniformF(0.4F, 0.8F));
  const float depth = wall ? rng.UniformF(0.3F, 0.38F) : rng.UniformF(0.56F, 0.62F);
  const float h = wall ? rng.UniformF(0.6F, 0.8F) : rng.UniformF(0.82F, 0.88F);
  BuildCabinetBody(d, b, w, depth, h, c, w > 0.65F ? 2 : 1, 0.0F, wall, rng);
  if (wall) {
    d.parts.front().faces |= kBottom;
    d.surfaces.push_back({{0, 0}, {0.5F * w - 0.04F, 0.5F * depth - 0.04F}, h, 0.3F, false});
  }
  d.movable = false;
}

void BuildCounter(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = "kitchen";
  d.truth.color = Pick(rng, {{"grey", 3}, {"white", 3}, {"black", 2}, {"brown", 2}, {"beige", 1}});
  d.truth.material = Pick(rng, {{"stone", 3}, {"wooden", 2}, {"metal", 0.5}});
  d.truth.texture = Pick(rng, {{"plain", 2}, {"shiny", 1.5}, {"patterned", 0.5}});
  d.truth.shape = "flat";
  const Rgb c = Tint(d.truth.color, rng);
  const float w = std::min(req.max_width, 3.2F);
  const float depth = std::min(req.max_depth, 0.64F);
  const float t = rng.UniformF(0.03F, 0.05F);
  b.Box(0, 0, 0, w, depth, t, c, kNoBack & ~kBottom, true);
  d.surfaces.push_back({{0, 0.02F}, {0.5F * w - 0.05F, 0.5F * depth - 0.08F}, t, 0.5F, false});
  d.movable = false;
}

void BuildShelf(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.color = Pick(rng, {{"white", 4}, {"brown", 4}, {"black", 1.2}, {"grey", 0.8}, {"beige", 0.4}});
  d.truth.material = Pick(rng, {{"wooden", 6}, {"metal", 1.2}, {"glass", 0.2}});
  d.truth.texture = d.truth.material == "wooden" ? "wooden" : "plain";
  const Rgb c = Tint(d.truth.color, rng);
  const bool wall_shelf = req.variant == 1;
  if (wall_shelf) {
    d.truth.lexical = "wall";
    d.truth.shape = "flat";
    const float w = std::min(req.max_width, rng.UniformF(0.5F, 1.2F));
    const float depth = rng.UniformF(0.18F, 0.3F);
    b.Box(0, 0.5F * depth, 0.0F, w, depth, 0.025F, c, kAllFaces & ~kYMinus, true);
    for (float sx : {-0.35F, 0.35F}) b.Box(sx * w, 0.06F, -0.12F, 0.02F, 0.12F, 0.12F, Tint("silver", rng));
    d.bounds = PartsBounds(d.parts);
    d.surfaces.push_back({{0, 0.5F * depth}, {0.5F * w - 0.03F, 0.5F * depth - 0.03F}, 0.025F, 0.35F, false});
    return;
  }
  d.truth.lexical = Pick(rng, {{"book", 3}, {"storage", 1.5}, {"open", 1}});
  d.truth.shape = "rectangular";
  const float w = std::min(req.max_width, rng.UniformF(0.6F, 1.2F));
  const float depth = std::min(req.max_depth, rng.UniformF(0.28F, 0.42F));
  const float h = std::min(req.max_height, rng.UniformF(0.8F, 2.0F));
  const int boards = std::max(2, static_cast<int>(std::lround(h / rng.UniformF(0.3F, 0.4F))));
  const float t = 0.022F;
  for (float sx : {-1.0F, 1.0F}) b.Box(sx * (0.5F * w - 0.5F * t), 0, 0, t, depth, h, c, kNoBack, true);
  if (rng.Bernoulli(0.7)) b.Box(0, -0.5F * depth + 0.005F, 0, w, 0.01F, h, Shade(c, 0.85F), kYPlus, true);
  for (int k = 0; k <= boards; ++k) {
    const float z = std::min(h - t, static_cast<float>(k) * (h - t) / static_cast<float>(boards));
    b.Box(0, 0, z, w - 2 * t, depth, t, c, kTop | kYPlus | (k == 0 ? 0 : kBottom), true);
    if (k < boards) {
      const float clearance = (h - t) / static_cast<float>(boards) - t;
      d.surfaces.push_back({{0, 0}, {0.5F * w - 0.04F, 0.5F * depth - 0.04F}, z + t, clearance, false});
    }
  }
  d.surfaces.push_back({{0, 0}, {0.5F * w - 0.04F, 0.5F * depth - 0.04F}, h, 0.6F, false});
  d.movable = h < 1.2F;
}

void BuildWardrobe(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"clothes", 1}, {"built-in", 0.5}, {"double", 1}});
  d.truth.color = Pick(rng, {{"white", 5}, {"brown", 4}, {"grey", 1}, {"black", 0.6}, {"beige", 0.6}});
  d.truth.material = Pick(rng, {{"wooden", 6}, {"metal", 0.4}});
  d.truth.texture = Pick(rng, {{"wooden", 2}, {"plain", 2}, {"shiny", 0.4}});
  d.truth.shape = "rectangular";
  d.truth.state = Pick(rng, {{"closed", 6}, {"open", 0.5}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = std::min(req.max_width, rng.UniformF(0.9F, 2.0F));
  const float depth = std::min(req.max_depth, rng.UniformF(0.55F, 0.65F));
  const float h = std::min(req.max_height, rng.UniformF(1.85F, 2.25F));
  BuildCabinetBody(d, b, w, depth, h, c, w > 1.4F ? 3 : 2, 0.0F, false, rng);
  d.surfaces.push_back({{0, 0}, {0.5F * w - 0.05F, 0.5F * depth - 0.05F}, h, 0.4F, false});
  d.movable = false;
}

void BuildNightstand(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"bedside", 2}, {"drawer", 1}});
  d.truth.color = Pick(rng, {{"white", 4}, {"brown", 4}, {"black", 1}, {"grey", 1}, {"beige", 0.5}});
  d.truth.material = Pick(rng, {{"wooden", 6}, {"metal", 0.4}, {"plastic", 0.3}});
  d.truth.texture = Pick(rng, {{"wooden", 2}, {"plain", 2}});
  d.truth.shape = Pick(rng, {{"rectangular", 3}, {"square", 2}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = rng.UniformF(0.38F, 0.55F);
  const float depth = rng.UniformF(0.33F, 0.45F);
  const float h = rng.UniformF(0.42F, 0.62F);
  BuildCabinetBody(d, b, w, depth, h, c, 1, 0.0F, false, rng);
  d.surfaces.push_back({{0, 0}, {0.5F * w - 0.04F, 0.5F * depth - 0.04F}, h, 1.0F, false});
}

// ---- screens, lights, appliances -----------------------------------------------------------

void BuildScreen(ObjectDesign& d, Rng& rng, bool tv) {
  Parts b(d.parts);
  d.truth.color = Pick(rng, {{"black", 8}, {"silver", 1}, {"white", 0.6}});
  d.truth.material = Pick(rng, {{"plastic", 3}, {"metal", 1}, {"glass", 1}});
  d.truth.texture = Pick(rng, {{"shiny", 2}, {"plain", 1}});
  d.truth.shape = "flat";
  d.truth.state = Pick(rng, {{"off", 4}, {"on", 1.5}});
  d.truth.lexical = tv ? Pick(rng, {{"flat screen", 2}, {"television", 1}}) : Pick(rng, {{"computer", 2}, {"screen", 1}});
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const Rgb screen = d.truth.state == "on" ? Tint("blue", rng, 20.0F) : Shade(c, 0.8F);
  const float w = tv ? rng.UniformF(0.85F, 1.45F) : rng.UniformF(0.48F, 0.68F);
  const float h = w * rng.UniformF(0.56F, 0.62F);
  const float t = tv ? rng.UniformF(0.04F, 0.08F) : rng.UniformF(0.03F, 0.05F);
  const float stand = tv ? rng.UniformF(0.05F, 0.12F) : rng.UniformF(0.08F, 0.16F);
  b.Box(0, 0, stand, w, t, h, c, kAllFaces);
  b.Box(0, 0.5F * t + 0.002F, stand + 0.02F, w - 0.04F, 0.004F, h - 0.04F, screen, kYPlus).density_scale = 0.6F;
  b.Box(0, -0.03F, 0, 0.06F, 0.04F, stand, c);
  b.Box(0, 0, 0, tv ? 0.35F * w : 0.22F, tv ? 0.22F : 0.18F, 0.015F, c, kTop | kYPlus | kXMinus | kXPlus);
}

void BuildLamp(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  int variant = req.variant;
  if (variant < 0) variant = static_cast<int>(rng.Weighted(std::array<double, 3>{0.55, 0.3, 0.15}));
  d.truth.color = Pick(rng, {{"white", 5}, {"black", 2}, {"silver", 1.5}, {"beige", 1.5}, {"brown", 0.8}, {"yellow", 0.4}});
  d.truth.material = Pick(rng, {{"metal", 3}, {"fabric", 1.5}, {"glass", 1}, {"plastic", 1}});
  d.truth.texture = "plain";
  d.truth.shape = Pick(rng, {{"round", 2}, {"cylindrical", 1}});
  d.truth.state = Pick(rng, {{"off", 3}, {"on", 1.5}});
  const Rgb c = Tint(d.truth.color, rng);
  const Rgb shade_c = d.truth.state == "on" ? Tint("yellow", rng, 10.0F) : Tint(Pick(rng, {{"white", 3}, {"beige", 2}}), rng);
  if (variant == 2) {  // ceiling lamp: hangs from the ceiling, design base at its bottom
    d.truth.lexical = "ceiling";
    const float r = rng.UniformF(0.15F, 0.3F);
    const float drop = rng.UniformF(0.3F, 0.7F);
    b.Frustum(0, 0, 0, r, r * 0.35F, rng.UniformF(0.15F, 0.25F), shade_c, kSide | kBottom).density_scale = 1.3F;
    b.Cylinder(0, 0, 0.15F, 0.006F, 0.006F, drop, c, kSide).density_scale = 4.0F;
    d.movable = false;
    return;
  }
  const bool floor_lamp = variant == 1;
  d.truth.lexical = floor_lamp ? "floor" : Pick(rng, {{"table", 2}, {"desk", 1}, {"bedside", 1}});
  const float h = floor_lamp ? rng.UniformF(1.35F, 1.8F) : rng.UniformF(0.32F, 0.6F);
  const float base_r = floor_lamp ? rng.UniformF(0.12F, 0.18F) : rng.UniformF(0.06F, 0.1F);
  const float shade_r = floor_lamp ? rng.UniformF(0.18F, 0.26F) : rng.UniformF(0.1F, 0.18F);
  const float shade_h = shade_r * rng.UniformF(0.9F, 1.4F);
  b.Cylinder(0, 0, 0, base_r, base_r, 0.03F, c, kSide | kTop);
  b.Cylinder(0, 0, 0.03F, 0.012F, 0.012F, h - shade_h - 0.03F, c, kSide).density_scale = 2.5F;
  b.Frustum(0, 0, h - shade_h, shade_r, shade_r * rng.UniformF(0.55F, 0.8F), shade_h, shade_c, kSide);
}

void BuildRadiator(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = "heating";
  d.truth.color = Pick(rng, {{"white", 8}, {"grey", 1}, {"silver", 0.6}});
  d.truth.material = "metal";
  d.truth.texture = Pick(rng, {{"striped", 2}, {"plain", 1}});
  d.truth.shape = "rectangular";
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float w = std::min(req.max_width, rng.UniformF(0.6F, 1.4F));
  const float depth = rng.UniformF(0.07F, 0.12F);
  const float h = rng.UniformF(0.45F, 0.7F);
  const float z0 = rng.UniformF(0.1F, 0.18F);
  const int fins = std::max(4, static_cast<int>(w / 0.07F));
  for (int k = 0; k < fins; ++k) {
    const float x = -0.5F * w + (static_cast<float>(k) + 0.5F) * w / static_cast<float>(fins);
    b.Box(x, 0.5F * depth + 0.03F, z0, 0.035F, depth, h, c, kAllFaces & ~kYMinus);
  }
  b.Box(0, 0.06F, z0 - 0.06F, 0.03F, 0.03F, 0.06F, c);
  d.surfaces.push_back({{0, 0.5F * depth + 0.03F}, {0.5F * w - 0.04F, 0.5F * depth - 0.01F}, z0 + h, 0.6F, false});
  d.movable = false;
}

void BuildRefrigerator(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"fridge", 2}, {"freezer", 0.5}});
  d.truth.color = Pick(rng, {{"white", 5}, {"silver", 3}, {"black", 1}, {"grey", 0.5}});
  d.truth.material = "metal";
  d.truth.texture = Pick(rng, {{"shiny", 2}, {"plain", 1}});
  d.truth.shape = "rectangular";
  d.truth.state = "closed";
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float w = rng.UniformF(0.55F, 0.75F);
  const float depth = rng.UniformF(0.6F, 0.7F);
  const float h = rng.UniformF(1.55F, 1.95F);
  b.Box(0, 0, 0, w, depth, h, c, kNoBack, true);
  b.Box(0, 0.5F * depth + 0.01F, 0.62F * h, w - 0.01F, 0.02F, 0.005F, Shade(c, 0.6F), kYPlus);
  b.Box(0.4F * w, 0.5F * depth + 0.03F, 0.35F * h, 0.025F, 0.03F, 0.45F, Tint("silver", rng));
  d.surfaces.push_back({{0, 0}, {0.5F * w - 0.04F, 0.5F * depth - 0.04F}, h, 0.5F, false});
  d.movable = false;
}

// ---- bathroom ------------------------------------------------------------------------------

void BuildToilet(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"toilet", 1}, {"wc", 0.5}});
  d.truth.color = Pick(rng, {{"white", 12}, {"beige", 0.5}, {"black", 0.2}});
  d.truth.material = "ceramic";
  d.truth.texture = "shiny";
  d.truth.shape = "round";
  d.truth.state = Pick(rng, {{"closed", 2}, {"open", 1}});
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float bowl_w = rng.UniformF(0.34F, 0.42F);
  const float bowl_d = rng.UniformF(0.45F, 0.55F);
  const float seat_h = rng.UniformF(0.38F, 0.44F);
  b.Frustum(0, 0.08F, 0, 0.12F, 0.5F * bowl_w, seat_h - 0.03F, c, kSide);
  d.parts.back().size.y() = 2.0F * 0.14F;
  b.Cylinder(0, 0.1F, seat_h - 0.03F, 0.5F * bowl_w, 0.5F * bowl_d, 0.03F, Shade(c, 0.97F), kSide | kTop);
  if (rng.Bernoulli(0.7)) {
    b.Box(0, -0.5F * bowl_d + 0.06F, seat_h, bowl_w + 0.04F, 0.18F, rng.UniformF(0.3F, 0.42F), c, kNoBack);
  }
  d.surfaces.push_back({{0, -0.5F * bowl_d + 0.06F}, {0.5F * bowl_w - 0.02F, 0.06F}, seat_h + 0.36F, 0.4F, false});
  d.movable = false;
}

void BuildSink(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  const bool kitchen = req.room == RoomType::kKitchen || req.variant == 1;
  d.truth.lexical = kitchen ? "kitchen" : Pick(rng, {{"bathroom", 2}, {"wash basin", 1}});
  d.truth.color = kitchen ? Pick(rng, {{"silver", 4}, {"white", 1}, {"black", 0.5}}) : Pick(rng, {{"white", 10}, {"beige", 0.3}});
  d.truth.material = kitchen ? "metal" : "ceramic";
  d.truth.texture = "shiny";
  d.truth.shape = kitchen ? "rectangular" : Pick(rng, {{"round", 2}, {"rectangular", 1}});
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float w = rng.UniformF(0.42F, 0.62F);
  const float depth = rng.UniformF(0.36F, 0.46F);
  const float basin_h = rng.UniformF(0.12F, 0.18F);
  // An open basin: bottom and four walls, rim at basin_h.
  const float t = 0.02F;
  const float z0 = kitchen ? 0.0F : rng.UniformF(0.66F, 0.72F);
  b.Box(0, 0, z0, w, depth, t, c, kTop | (kitchen ? 0 : kBottom));
  b.Box(-0.5F * w + 0.5F * t, 0, z0, t, depth, basin_h, c, kAllFaces & ~kBottom);
  b.Box(0.5F * w - 0.5F * t, 0, z0, t, depth, basin_h, c, kAllFaces & ~kBottom);
  b.Box(0, -0.5F * depth + 0.5F * t, z0, w, t, basin_h, c, kAllFaces & ~kBottom & ~kYMinus);
  b.Box(0, 0.5F * depth - 0.5F * t, z0, w, t, basin_h, c, kAllFaces & ~kBottom);
  const Rgb tap = Tint("silver", rng, 6.0F);
  b.Cylinder(0, -0.5F * depth + 0.05F, z0 + basin_h, 0.015F, 0.015F, 0.2F, tap, kSide | kTop).density_scale = 3.0F;
  b.Box(0, -0.5F * depth + 0.1F, z0 + basin_h + 0.17F, 0.025F, 0.12F, 0.025F, tap).density_scale = 3.0F;
  if (!kitchen) {
    b.Cylinder(0, -0.05F, 0, 0.08F, 0.08F, z0, c, kSide);  // pedestal
  }
  d.movable = false;
}

void BuildBathtub(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = "bath";
  d.truth.color = Pick(rng, {{"white", 12}, {"beige", 0.4}});
  d.truth.material = Pick(rng, {{"ceramic", 3}, {"plastic", 1}});
  d.truth.texture = "shiny";
  d.truth.shape = "rectangular";
  d.truth.state = Pick(rng, {{"empty", 4}, {"full", 0.3}});
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float w = std::min(req.max_width, rng.UniformF(1.4F, 1.8F));
  const float depth = rng.UniformF(0.68F, 0.82F);
  const float h = rng.UniformF(0.5F, 0.6F);
  const float t = 0.06F;
  b.Box(0, 0, 0, w, depth, h, c, kYPlus | kXMinus | kXPlus);
  b.Box(0, 0, h - 0.01F, w, depth, 0.01F, c, kTop).density_scale = 0.25F;  // rim area
  b.Box(0, 0, 0.06F, w - 2 * t, depth - 2 * t, 0.01F, c, kTop);            // inner bottom
  b.Box(0, 0.5F * depth - t, 0.06F, w - 2 * t, 0.01F, h - 0.07F, c, kYMinus);
  b.Box(0, -0.5F * depth + t, 0.06F, w - 2 * t, 0.01F, h - 0.07F, c, kYPlus);
  b.Box(0.5F * w - t, 0, 0.06F, 0.01F, depth - 2 * t, h - 0.07F, c, kXMinus);
  b.Box(-0.5F * w + t, 0, 0.06F, 0.01F, depth - 2 * t, h - 0.07F, c, kXPlus);
  d.movable = false;
}

void BuildTowel(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.color = Pick(rng, {{"white", 5}, {"blue", 2}, {"grey", 1.5}, {"beige", 1}, {"red", 0.8}, {"green", 0.7}, {"pink", 0.7}, {"yellow", 0.4}, {"purple", 0.3}});
  d.truth.material = "fabric";
  d.truth.texture = Pick(rng, {{"soft", 3}, {"striped", 1}, {"plain", 1}});
  const Rgb c = Tint(d.truth.color, rng);
  if (req.variant == 1) {  // folded on a surface
    d.truth.lexical = "folded";
    d.truth.shape = "rectangular";
    d.truth.state = "folded";
    b.Box(0, 0, 0, rng.UniformF(0.25F, 0.35F), rng.UniformF(0.18F, 0.25F), rng.UniformF(0.05F, 0.12F), c, kNoBottom, true);
    d.small = true;
    return;
  }
  d.truth.lexical = Pick(rng, {{"bath", 2}, {"hand", 1.5}});
  d.truth.shape = "flat";
  d.truth.state = "hanging";
  const float w = rng.UniformF(0.3F, 0.7F);
  const float h = rng.UniformF(0.35F, 0.8F);
  const float gap = 0.03F;
  b.Box(0, gap + 0.02F, 0, w, 0.04F, h, c, kAllFaces & ~kYMinus, true);
  b.Box(0, gap + 0.01F, h - 0.01F, w + 0.06F, 0.02F, 0.02F, Tint("silver", rng));
}

void BuildMirror(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"wall", 1}, {"bathroom", 1}});
  d.truth.color = Pick(rng, {{"silver", 4}, {"white", 1.5}, {"black", 0.5}, {"brown", 0.5}});
  d.truth.material = "glass";
  d.truth.texture = "shiny";
  d.truth.shape = Pick(rng, {{"rectangular", 4}, {"round", 1}});
  const Rgb c = Tint(d.truth.color, rng, 10.0F);
  const float w = rng.UniformF(0.4F, 0.9F);
  const float h = d.truth.shape == "round" ? w : rng.UniformF(0.5F, 1.0F);
  b.Box(0, 0.012F, 0, w, 0.024F, h, c, kAllFaces & ~kYMinus, true).density_scale = 0.6F;
  const Rgb frame = Tint(Pick(rng, {{"silver", 1}, {"black", 1}, {"brown", 1}}), rng);
  b.Box(0, 0.026F, 0, w, 0.008F, 0.03F, frame, kYPlus | kTop);
  b.Box(0, 0.026F, h - 0.03F, w, 0.008F, 0.03F, frame, kYPlus | kTop);
  d.movable = false;
}

// ---- soft things ----------------------------------------------------------------------------

void BuildPillow(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"cushion", 2}, {"sofa", 0.7}, {"bed", 0.8}, {"decorative", 0.5}});
  d.truth.color = Pick(rng, {{"white", 4}, {"grey", 2}, {"blue", 1.5}, {"beige", 1.5}, {"red", 1}, {"green", 0.8}, {"yellow", 0.7}, {"pink", 0.6}, {"orange", 0.5}, {"purple", 0.4}, {"black", 0.4}, {"brown", 0.6}});
  d.truth.material = "fabric";
  d.truth.texture = Pick(rng, {{"soft", 4}, {"patterned", 1.2}, {"striped", 0.6}, {"plain", 1}});
  d.truth.shape = Pick(rng, {{"rectangular", 2}, {"square", 2}, {"round", 0.3}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = rng.UniformF(0.38F, 0.65F);
  const float depth = d.truth.shape == "square" ? w : w * rng.UniformF(0.6F, 0.8F);
  const float h = rng.UniformF(0.1F, 0.2F);
  b.Ellipsoid(0, 0, 0, w, depth, h, c, kAllFaces);
  d.parts.back().solid = false;
  d.small = true;
}

void BuildCurtain(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"window", 2}, {"shower", req.room == RoomType::kBathroom ? 3.0 : 0.0}, {"drape", 0.6}});
  d.truth.color = Pick(rng, {{"white", 4}, {"beige", 2.5}, {"grey", 1.5}, {"blue", 1}, {"brown", 0.8}, {"green", 0.6}, {"red", 0.5}, {"yellow", 0.3}});
  d.truth.material = "fabric";
  d.truth.texture = Pick(rng, {{"soft", 2}, {"patterned", 1}, {"striped", 0.6}, {"plain", 1.5}});
  d.truth.shape = "flat";
  d.truth.state = Pick(rng, {{"open", 2}, {"closed", 1}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = std::min(req.max_width, rng.UniformF(0.4F, 1.2F));
  const float h = std::min(req.max_height, req.room_height - rng.UniformF(0.05F, 0.25F));
  // Pleats: panels in a zig-zag in front of the wall.
  const int pleats = std::max(2, static_cast<int>(w / 0.12F));
  const float pw = w / static_cast<float>(pleats);
  for (int k = 0; k < pleats; ++k) {
    Primitive& p = b.Box(-0.5F * w + (static_cast<float>(k) + 0.5F) * pw, 0.07F, 0.02F, pw * 1.06F, 0.01F, h - 0.02F, Shade(c, k % 2 == 0 ? 1.0F : 0.93F), kYPlus | kYMinus);
    p.yaw = (k % 2 == 0 ? 0.35F : -0.35F);
  }
  b.Cylinder(0, 0.07F, h, 0.012F, 0.012F, 0.02F, Tint("silver", rng), kSide);
  d.parts.back().size = Eigen::Vector3f(w + 0.1F, 0.024F, 0.024F);
  d.parts.back().kind = PrimitiveKind::kBox;
  d.movable = false;
}

void BuildClothes(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.color = Pick(rng, {{"blue", 2}, {"black", 2}, {"white", 2}, {"grey", 2}, {"red", 1}, {"green", 0.7}, {"beige", 0.7}, {"pink", 0.6}, {"brown", 0.6}, {"purple", 0.3}, {"yellow", 0.3}});
  d.truth.material = "fabric";
  d.truth.texture = Pick(rng, {{"soft", 3}, {"patterned", 0.8}, {"striped", 0.5}, {"plain", 1}});
  d.truth.shape = "irregular";
  d.truth.state = Pick(rng, {{"messy", 2}, {"folded", 1}});
  const Rgb c = Tint(d.truth.color, rng);
  if (req.variant == 1) {  // hanging on a wall hook / door
    d.truth.lexical = Pick(rng, {{"jacket", 2}, {"coat", 1.5}});
    d.truth.state = "hanging";
    const float w = rng.UniformF(0.35F, 0.55F);
    const float h = rng.UniformF(0.6F, 1.0F);
    b.Box(0, 0.08F, 0, w, 0.1F, h, c, kAllFaces & ~kYMinus, true);
    b.Ellipsoid(0, 0.09F, h - 0.05F, w * 0.7F, 0.12F, 0.14F, c, kAllFaces);
    return;
  }
  d.truth.lexical = Pick(rng, {{"pile", 2}, {"shirt", 1}, {"trousers", 0.7}, {"sweater", 0.5}});
  const int blobs = rng.UniformInt(1, 3);
  for (int k = 0; k < blobs; ++k) {
    const Rgb ck = Shade(c, rng.UniformF(0.88F, 1.08F));
    b.Ellipsoid(rng.UniformF(-0.12F, 0.12F), rng.UniformF(-0.1F, 0.1F), 0, rng.UniformF(0.25F, 0.5F),
                rng.UniformF(0.2F, 0.4F), rng.UniformF(0.06F, 0.16F), ck, kAllFaces);
  }
  d.small = true;
}

void BuildBlanket(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"duvet", 2}, {"throw", 1}, {"bedspread", 1}});
  d.truth.color = Pick(rng, {{"white", 4}, {"grey", 2}, {"blue", 1.5}, {"beige", 1.5}, {"red", 0.6}, {"green", 0.5}, {"pink", 0.5}, {"brown", 0.6}, {"purple", 0.3}});
  d.truth.material = "fabric";
  d.truth.texture = Pick(rng, {{"soft", 3}, {"patterned", 1}, {"striped", 0.5}});
  d.truth.shape = "flat";
  d.truth.state = Pick(rng, {{"messy", 1}, {"folded", 1}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = std::min(req.max_width, rng.UniformF(0.8F, 1.8F));
  const float depth = std::min(req.max_depth, rng.UniformF(0.5F, 1.4F));
  b.Box(0, 0, 0, w, depth, rng.UniformF(0.03F, 0.07F), c, kNoBottom, true);
  d.small = true;
}

void BuildRug(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"carpet", 2}, {"mat", 1}, {"area", 0.6}});
  d.truth.color = Pick(rng, {{"grey", 2.5}, {"beige", 2.5}, {"red", 1}, {"blue", 1}, {"brown", 1.5}, {"white", 1}, {"black", 0.6}, {"green", 0.5}});
  d.truth.material = "fabric";
  d.truth.texture = Pick(rng, {{"patterned", 2}, {"soft", 2}, {"striped", 0.8}, {"plain", 1}});
  d.truth.shape = Pick(rng, {{"rectangular", 4}, {"round", 0.6}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = std::min(req.max_width, rng.UniformF(0.6F, 2.4F));
  const float depth = std::min(req.max_depth, rng.UniformF(0.5F, 1.7F));
  if (d.truth.shape == "round") {
    b.Cylinder(0, 0, 0, 0.5F * std::min(w, depth), 0.5F * std::min(w, depth), 0.015F, c, kSide | kTop);
  } else {
    b.Box(0, 0, 0, w, depth, 0.015F, c, kNoBottom, true);
  }
  d.parts.back().solid = true;
}

// ---- small objects --------------------------------------------------------------------------

void BuildBox(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"cardboard", 3}, {"storage", 1.5}, {"shoe", 0.5}, {"package", 0.7}});
  d.truth.material = d.truth.lexical == "storage" ? Pick(rng, {{"plastic", 2}, {"wooden", 1}}) : "paper";
  d.truth.color = d.truth.material == "paper" ? Pick(rng, {{"brown", 6}, {"beige", 2}, {"white", 1.5}}) : Pick(rng, {{"white", 2}, {"grey", 1}, {"blue", 1}, {"black", 0.6}});
  d.truth.texture = "plain";
  d.truth.shape = Pick(rng, {{"rectangular", 3}, {"square", 2}});
  const Rgb c = Tint(d.truth.color, rng);
  const float s = rng.UniformF(0.18F, 0.6F);
  const float w = s;
  const float depth = d.truth.shape == "square" ? s : s * rng.UniformF(0.55F, 0.9F);
  const float h = d.truth.shape == "square" ? s : s * rng.UniformF(0.4F, 0.9F);
  b.Box(0, 0, 0, w, depth, h, c, kNoBottom, true);
  if (rng.Bernoulli(0.3)) b.Box(0, 0, h - 0.002F, w * 0.98F, 0.01F, 0.004F, Shade(c, 0.7F), kTop);
  d.surfaces.push_back({{0, 0}, {0.5F * w - 0.02F, 0.5F * depth - 0.02F}, h, 0.8F, false});
  d.small = s < 0.4F;
}

void BuildPlant(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  const bool big = req.variant == 1 || (req.variant < 0 && rng.Bernoulli(0.5));
  d.truth.lexical = big ? Pick(rng, {{"potted", 2}, {"tree", 1}}) : Pick(rng, {{"potted", 2}, {"flower", 1}, {"succulent", 0.5}});
  d.truth.color = "green";
  const std::string pot_color = Pick(rng, {{"white", 3}, {"brown", 2}, {"grey", 1}, {"black", 1}, {"orange", 0.8}});
  d.truth.color2 = pot_color;
  d.truth.material = Pick(rng, {{"ceramic", 2}, {"plastic", 1.5}});
  d.truth.texture = Pick(rng, {{"leafy", 3}, {"plain", 0.5}});
  d.truth.shape = Pick(rng, {{"round", 2}, {"tall", big ? 1.0 : 0.1}});
  const Rgb leaves = Tint("green", rng, 20.0F);
  const Rgb pot = Tint(pot_color, rng);
  const float pot_r = big ? rng.UniformF(0.12F, 0.22F) : rng.UniformF(0.05F, 0.1F);
  const float pot_h = big ? rng.UniformF(0.22F, 0.4F) : rng.UniformF(0.08F, 0.15F);
  b.Frustum(0, 0, 0, pot_r * 0.8F, pot_r, pot_h, pot, kSide | kTop);
  const float fh = big ? rng.UniformF(0.4F, 1.3F) : rng.UniformF(0.12F, 0.35F);
  const float fw = big ? rng.UniformF(0.35F, 0.8F) : rng.UniformF(0.12F, 0.3F);
  const int clumps = big ? rng.UniformInt(2, 4) : rng.UniformInt(1, 2);
  for (int k = 0; k < clumps; ++k) {
    const float sc = rng.UniformF(0.6F, 1.0F);
    b.Ellipsoid(rng.UniformF(-0.15F, 0.15F) * fw, rng.UniformF(-0.15F, 0.15F) * fw,
                pot_h + rng.UniformF(0.0F, 0.4F) * fh, fw * sc, fw * sc, fh * sc * 0.7F,
                Shade(leaves, rng.UniformF(0.85F, 1.1F)), kAllFaces)
        .density_scale = 0.8F;
  }
  d.small = !big;
}

void BuildTrashCan(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"bin", 2}, {"waste", 1}, {"recycling", 0.5}});
  d.truth.color = Pick(rng, {{"black", 3}, {"grey", 2}, {"white", 2}, {"silver", 1.5}, {"blue", 0.7}, {"green", 0.4}});
  d.truth.material = Pick(rng, {{"plastic", 3}, {"metal", 1.5}});
  d.truth.texture = "plain";
  d.truth.shape = Pick(rng, {{"cylindrical", 3}, {"rectangular", 1}});
  d.truth.state = Pick(rng, {{"empty", 2}, {"full", 1}});
  const Rgb c = Tint(d.truth.color, rng);
  const float r = rng.UniformF(0.11F, 0.2F);
  const float h = rng.UniformF(0.28F, 0.55F);
  if (d.truth.shape == "cylindrical") {
    b.Frustum(0, 0, 0, r * 0.85F, r, h, c, kSide);
    b.Cylinder(0, 0, 0.02F, r * 0.8F, r * 0.8F, 0.005F, Shade(c, 0.6F), kTop).density_scale = 0.5F;
  } else {
    b.Box(0, 0, 0, 2 * r, 1.5F * r, h, c, kXMinus | kXPlus | kYMinus | kYPlus);
    b.Box(0, 0, 0.02F, 1.9F * r, 1.4F * r, 0.005F, Shade(c, 0.6F), kTop).density_scale = 0.5F;
  }
}

void BuildBag(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"backpack", 2}, {"handbag", 1}, {"shopping", 0.8}, {"travel", 0.5}});
  d.truth.color = Pick(rng, {{"black", 4}, {"blue", 1.5}, {"grey", 1.5}, {"brown", 1.2}, {"red", 0.8}, {"white", 0.8}, {"green", 0.4}});
  d.truth.material = Pick(rng, {{"fabric", 3}, {"leather", 1.2}, {"plastic", 0.8}});
  d.truth.texture = Pick(rng, {{"plain", 2}, {"soft", 1}});
  d.truth.shape = "irregular";
  const Rgb c = Tint(d.truth.color, rng);
  const float w = rng.UniformF(0.25F, 0.45F);
  const float depth = rng.UniformF(0.14F, 0.25F);
  const float h = rng.UniformF(0.25F, 0.48F);
  b.Box(0, 0, 0, w, depth, h * 0.8F, c, kNoBottom, true);
  b.Ellipsoid(0, 0, h * 0.6F, w, depth, h * 0.4F, c, kAllFaces & ~kBottom);
  d.small = true;
}

void BuildBook(ObjectDesign& d, const DesignRequest& req, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"book", 2}, {"magazine", 0.6}, {"notebook", 0.4}});
  d.truth.color = Pick(rng, {{"white", 2}, {"blue", 1.5}, {"red", 1.5}, {"black", 1.2}, {"green", 0.8}, {"yellow", 0.6}, {"brown", 0.6}, {"orange", 0.4}});
  d.truth.material = "paper";
  d.truth.texture = Pick(rng, {{"plain", 2}, {"patterned", 1}});
  d.truth.shape = "rectangular";
  d.truth.state = Pick(rng, {{"closed", 3}, {"open", 0.3}});
  const Rgb c = Tint(d.truth.color, rng, 25.0F);
  const float w = rng.UniformF(0.14F, 0.28F);
  const float l = rng.UniformF(0.2F, 0.32F);
  const float t = rng.UniformF(0.015F, 0.06F);
  if (req.variant == 1) {  // standing on a shelf
    b.Box(0, 0, 0, t, w, l, c, kNoBottom, true);
  } else {  // lying
    b.Box(0, 0, 0, w, l, t, c, kNoBottom, true);
  }
  d.small = true;
}

void BuildPicture(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"painting", 2}, {"photo", 1.2}, {"poster", 1}, {"frame", 0.8}});
  d.truth.color = Pick(rng, {{"white", 2}, {"black", 2}, {"brown", 1.5}, {"blue", 1}, {"red", 0.8}, {"green", 0.7}, {"yellow", 0.5}, {"orange", 0.4}, {"grey", 1}});
  d.truth.material = Pick(rng, {{"paper", 1.5}, {"wooden", 1}, {"glass", 0.8}});
  d.truth.texture = Pick(rng, {{"patterned", 2}, {"colorful", 1}, {"plain", 1}});
  d.truth.shape = Pick(rng, {{"rectangular", 4}, {"square", 1.5}, {"flat", 1}});
  const Rgb c = Tint(d.truth.color, rng, 22.0F);
  const float w = rng.UniformF(0.25F, 1.1F);
  const float h = d.truth.shape == "square" ? w : w * rng.UniformF(0.55F, 1.3F);
  const float t = rng.UniformF(0.015F, 0.035F);
  b.Box(0, 0.5F * t, 0, w, t, h, c, kAllFaces & ~kYMinus, true);
  const Rgb frame = Tint(Pick(rng, {{"black", 2}, {"brown", 1.5}, {"white", 1}, {"silver", 0.5}}), rng);
  b.Box(0, t + 0.002F, 0, w, 0.004F, 0.03F, frame, kYPlus | kTop);
  b.Box(0, t + 0.002F, h - 0.03F, w, 0.004F, 0.03F, frame, kYPlus | kTop);
  d.movable = false;
}

void BuildBasket(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"laundry", 2}, {"storage", 1}, {"wicker", 1}});
  d.truth.color = Pick(rng, {{"brown", 3}, {"beige", 2}, {"white", 1.5}, {"grey", 1}, {"black", 0.4}});
  d.truth.material = Pick(rng, {{"plastic", 2}, {"wooden", 1}, {"fabric", 1}});
  d.truth.texture = Pick(rng, {{"patterned", 2}, {"plain", 1}});
  d.truth.shape = Pick(rng, {{"rectangular", 2}, {"round", 1.5}});
  const Rgb c = Tint(d.truth.color, rng);
  const float w = rng.UniformF(0.3F, 0.55F);
  const float depth = w * rng.UniformF(0.6F, 0.9F);
  const float h = rng.UniformF(0.2F, 0.45F);
  if (d.truth.shape == "round") {
    b.Frustum(0, 0, 0, 0.45F * w, 0.5F * w, h, c, kSide);
  } else {
    b.Box(0, 0, 0, w, depth, h, c, kXMinus | kXPlus | kYMinus | kYPlus);
  }
  b.Box(0, 0, 0.02F, w * 0.85F, depth * 0.85F, 0.01F, Shade(c, 0.7F), kTop).density_scale = 0.6F;
  d.small = true;
}

void BuildBottle(ObjectDesign& d, Rng& rng) {
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"water", 1}, {"wine", 0.6}, {"shampoo", 0.6}, {"soap", 0.5}});
  d.truth.color = Pick(rng, {{"green", 1.5}, {"white", 2}, {"blue", 1}, {"silver", 0.5}, {"brown", 0.8}, {"red", 0.5}, {"black", 0.5}});
  d.truth.material = Pick(rng, {{"plastic", 3}, {"glass", 2}});
  d.truth.texture = Pick(rng, {{"shiny", 2}, {"plain", 1}});
  d.truth.shape = "cylindrical";
  d.truth.state = Pick(rng, {{"full", 2}, {"empty", 1}});
  const Rgb c = Tint(d.truth.color, rng, 20.0F);
  const float r = rng.UniformF(0.028F, 0.05F);
  const float h = rng.UniformF(0.16F, 0.33F);
  b.Cylinder(0, 0, 0, r, r, 0.7F * h, c, kSide);
  b.Frustum(0, 0, 0.7F * h, r, 0.35F * r, 0.3F * h, c, kSide | kTop);
  for (auto& p : d.parts) p.density_scale = 2.5F;
  d.small = true;
}

void BuildGenericObject(ObjectDesign& d, Rng& rng) {
  // Unlabelled clutter ("object"): one to three primitives of random kind and size. Its shapes
  // overlap those of boxes, bottles, bags and baskets on purpose.
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"item", 2}, {"stuff", 1}, {"decoration", 1}, {"device", 0.8}, {"container", 0.8}, {"toy", 0.4}});
  d.truth.color = Pick(rng, {{"white", 3}, {"black", 2.5}, {"grey", 2}, {"brown", 1.5}, {"blue", 1}, {"red", 0.8}, {"green", 0.6}, {"silver", 0.8}, {"yellow", 0.4}, {"orange", 0.3}, {"pink", 0.3}, {"beige", 0.6}});
  d.truth.material = Pick(rng, {{"plastic", 3}, {"metal", 1.2}, {"wooden", 1}, {"paper", 0.8}, {"fabric", 0.8}, {"glass", 0.5}, {"ceramic", 0.4}});
  d.truth.texture = Pick(rng, {{"plain", 3}, {"shiny", 1}, {"patterned", 0.5}});
  const Rgb c = Tint(d.truth.color, rng, 18.0F);
  const int kind = static_cast<int>(rng.Weighted(std::array<double, 4>{0.45, 0.25, 0.15, 0.15}));
  const float s = std::exp(rng.UniformF(std::log(0.06F), std::log(0.45F)));
  if (kind == 0) {
    d.truth.shape = "rectangular";
    b.Box(0, 0, 0, s, s * rng.UniformF(0.3F, 1.0F), s * rng.UniformF(0.2F, 1.2F), c, kNoBottom, true);
  } else if (kind == 1) {
    d.truth.shape = "cylindrical";
    const float r = 0.5F * s * rng.UniformF(0.4F, 1.0F);
    b.Cylinder(0, 0, 0, r, r, s * rng.UniformF(0.4F, 1.5F), c, kSide | kTop);
  } else if (kind == 2) {
    d.truth.shape = "round";
    b.Ellipsoid(0, 0, 0, s, s * rng.UniformF(0.6F, 1.0F), s * rng.UniformF(0.4F, 1.0F), c, kAllFaces);
  } else {
    d.truth.shape = "irregular";
    const float h = s * rng.UniformF(0.3F, 0.8F);
    b.Box(0, 0, 0, s, s * rng.UniformF(0.4F, 0.9F), h, c, kNoBottom, true);
    b.Box(rng.UniformF(-0.2F, 0.2F) * s, 0, h, s * 0.5F, s * 0.4F, s * rng.UniformF(0.2F, 0.6F),
          Shade(c, rng.UniformF(0.7F, 1.1F)), kNoBottom, true);
  }
  for (auto& p : d.parts) p.density_scale = 1.6F;
  d.small = true;
}

void BuildPlainObject(ObjectDesign& d, Rng& rng) {
  // Plain clutter: one closed block in a dull colour, sizes of boxes and bins, no second part,
  // the same few words for all of them. Nothing but size tells two of them apart.
  Parts b(d.parts);
  d.truth.lexical = Pick(rng, {{"item", 3}, {"stuff", 1}, {"container", 1}});
  d.truth.color = Pick(rng, {{"white", 3}, {"grey", 3}, {"beige", 1.5}, {"black", 1}});
  d.truth.material = Pick(rng, {{"plastic", 2}, {"paper", 1}});
  d.truth.texture = "plain";
  d.truth.shape = "rectangular";
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float s = rng.UniformF(0.15F, 0.4F);
  b.Box(0, 0, 0, s, s * rng.UniformF(0.7F, 1.0F), s * rng.UniformF(0.6F, 1.0F), c, kNoBottom, true);
  for (auto& p : d.parts) p.density_scale = 1.6F;
  d.small = true;
}

std::string SizeWord(const ObjectDesign& d, Rng& rng) {
  // Relative to typical sizes of the category: words for the extremes only.
  const Eigen::Vector3f s = d.Size();
  const float footprint = s.x() * s.y();
  switch (d.label) {
    case Label::kTable: case Label::kSofa: case Label::kBed: case Label::kWardrobe:
    case Label::kRug: case Label::kShelf: case Label::kCabinet:
      if (footprint > 1.6F || s.z() > 1.9F) return "big";
      if (footprint < 0.35F) return "small";
      return s.z() < 0.5F ? "low" : "";
    case Label::kPlant: case Label::kLamp:
      return s.z() > 1.2F ? "tall" : (s.z() < 0.4F ? "small" : "");
    default:
      if (rng.Bernoulli(0.5)) return footprint * s.z() > 0.15F ? "big" : "small";
      return "";
  }
}

}  // namespace

std::string_view RoomTypeName(RoomType type) {
  switch (type) {
    case RoomType::kBedroom: return "bedroom";
    case RoomType::kLivingRoom: return "living room";
    case RoomType::kKitchen: return "kitchen";
    case RoomType::kOffice: return "office";
    case RoomType::kBathroom: return "bathroom";
    case RoomType::kCorridor: return "corridor";
    case RoomType::kCount: break;
  }
  return "room";
}

float ObjectDesign::Volume() const {
  const Eigen::Vector3f s = Size();
  return s.x() * s.y() * s.z();
}

AttributeMap AnnotateAttributes(const DesignTruth& truth, const std::string& size_word,
                                Rng& rng) {
  AttributeMap attributes;
  auto add = [&](const char* kind, const std::string& word, double p) {
    if (!word.empty() && rng.Bernoulli(p)) attributes[kind].push_back(word);
  };
  add("lexical", truth.lexical, 0.8);
  add("color", truth.color, 0.74);
  if (attributes.count("color") && !truth.color2.empty()) add("color", truth.color2, 0.35);
  add("texture", truth.texture, 0.38);
  add("shape", truth.shape, 0.33);
  add("material", truth.material, 0.28);
  add("state", truth.state, 0.6);
  add("size", size_word, 0.3);
  if (rng.Bernoulli(0.05)) {
    attributes["other"].push_back(rng.Bernoulli(0.5) ? "used" : "clean");
  }
  return attributes;
}

ObjectDesign BuildDesign(const DesignRequest& request, Rng& rng) {
  ObjectDesign d;
  d.label = request.label;
  switch (request.label) {
    case Label::kChair: BuildChair(d, request, rng); break;
    case Label::kArmchair: BuildArmchair(d, rng); break;
    case Label::kStool: BuildStool(d, rng); break;
    case Label::kTable: BuildTable(d, request, rng, false); break;
    case Label::kDesk: BuildTable(d, request, rng, true); break;
    case Label::kSofa: BuildSofa(d, rng); break;
    case Label::kBed: BuildBed(d, rng); break;
    case Label::kCabinet: BuildCabinet(d, request, rng); break;
    case Label::kKitchenCabinet: BuildKitchenCabinet(d, request, rng); break;
    case Label::kShelf: BuildShelf(d, request, rng); break;
    case Label::kWardrobe: BuildWardrobe(d, request, rng); break;
    case Label::kNightstand: BuildNightstand(d, rng); break;
    case Label::kCounter: BuildCounter(d, request, rng); break;
    case Label::kTv: BuildScreen(d, rng, true); break;
    case Label::kMonitor: BuildScreen(d, rng, false); break;
    case Label::kLamp: BuildLamp(d, request, rng); break;
    case Label::kRadiator: BuildRadiator(d, request, rng); break;
    case Label::kRefrigerator: BuildRefrigerator(d, rng); break;
    case Label::kToilet: BuildToilet(d, rng); break;
    case Label::kSink: BuildSink(d, request, rng); break;
    case Label::kBathtub: BuildBathtub(d, request, rng); break;
    case Label::kTowel: BuildTowel(d, request, rng); break;
    case Label::kMirror: BuildMirror(d, rng); break;
    case Label::kPillow: BuildPillow(d, rng); break;
    case Label::kCurtain: BuildCurtain(d, request, rng); break;
    case Label::kClothes: BuildClothes(d, request, rng); break;
    case Label::kBlanket: BuildBlanket(d, request, rng); break;
    case Label::kRug: BuildRug(d, request, rng); break;
    case Label::kBox: BuildBox(d, rng); break;
    case Label::kPlant: BuildPlant(d, request, rng); break;
    case Label::kTrashCan: BuildTrashCan(d, rng); break;
    case Label::kBag: BuildBag(d, rng); break;
    case Label::kBook: BuildBook(d, request, rng); break;
    case Label::kPicture: BuildPicture(d, rng); break;
    case Label::kBasket: BuildBasket(d, rng); break;
    case Label::kBottle: BuildBottle(d, rng); break;
    case Label::kWall: case Label::kFloor: case Label::kCeiling: case Label::kDoor:
    case Label::kWindow: case Label::kObject: case Label::kCount:
      d.label = Label::kObject;
      if (request.label == Label::kObject && request.variant == kPlainClutterVariant) {
        BuildPlainObject(d, rng);
      } else {
        BuildGenericObject(d, rng);
      }
      break;
  }
  if (d.bounds.isEmpty()) d.bounds = PartsBounds(d.parts);
  d.attributes = AnnotateAttributes(d.truth, SizeWord(d, rng), rng);
  return d;
}

ObjectDesign BuildWall(float length, float height, const std::string& color, Rng& rng) {
  ObjectDesign d;
  d.label = Label::kWall;
  d.truth.color = color;
  d.truth.material = Pick(rng, {{"concrete", 2}, {"plaster", 2}, {"wooden", 0.2}});
  d.truth.texture = Pick(rng, {{"plain", 4}, {"patterned", 0.3}, {"tiled", 0.3}});
  d.truth.shape = "flat";
  d.truth.lexical = Pick(rng, {{"wall", 3}, {"partition", 0.3}});
  Parts b(d.parts);
  b.Box(0, -0.05F, 0, length, 0.1F, height, Tint(color, rng, 6.0F), kYPlus);
  d.bounds = PartsBounds(d.parts);
  d.attributes = AnnotateAttributes(d.truth, length > 4.0F ? "big" : "", rng);
  d.movable = false;
  return d;
}

ObjectDesign BuildFloor(float width, float depth, Rng& rng) {
  ObjectDesign d;
  d.label = Label::kFloor;
  d.truth.material = Pick(rng, {{"wooden", 4}, {"stone", 1.5}, {"ceramic", 1.5}, {"fabric", 1}});
  d.truth.color = d.truth.material == "wooden" ? Pick(rng, {{"brown", 4}, {"beige", 1.5}, {"grey", 1}})
                                               : Pick(rng, {{"grey", 3}, {"white", 1.5}, {"beige", 1.5}, {"brown", 0.5}});
  d.truth.texture = d.truth.material == "wooden" ? "wooden" : (d.truth.material == "fabric" ? "soft" : "tiled");
  d.truth.shape = "flat";
  d.truth.lexical = Pick(rng, {{"ground", 1}, {"parquet", d.truth.material == "wooden" ? 1.0 : 0.0}, {"carpet", d.truth.material == "fabric" ? 2.0 : 0.0}});
  Parts b(d.parts);
  b.Box(0, 0, -0.05F, width, depth, 0.05F, Tint(d.truth.color, rng, 6.0F), kTop);
  d.bounds = PartsBounds(d.parts);
  d.attributes = AnnotateAttributes(d.truth, "", rng);
  d.movable = false;
  return d;
}

ObjectDesign BuildCeiling(float width, float depth, Rng& rng) {
  ObjectDesign d;
  d.label = Label::kCeiling;
  d.truth.color = Pick(rng, {{"white", 12}, {"beige", 0.5}, {"grey", 0.5}});
  d.truth.material = Pick(rng, {{"plaster", 3}, {"concrete", 1}});
  d.truth.texture = "plain";
  d.truth.shape = "flat";
  d.truth.lexical = "ceiling";
  Parts b(d.parts);
  b.Box(0, 0, 0, width, depth, 0.05F, Tint(d.truth.color, rng, 5.0F), kBottom);
  d.bounds = PartsBounds(d.parts);
  d.attributes = AnnotateAttributes(d.truth, "", rng);
  d.movable = false;
  return d;
}

ObjectDesign BuildDoor(float wall_space, Rng& rng) {
  ObjectDesign d;
  d.label = Label::kDoor;
  d.truth.color = Pick(rng, {{"white", 6}, {"brown", 3}, {"grey", 0.6}, {"black", 0.3}});
  d.truth.material = Pick(rng, {{"wooden", 6}, {"metal", 0.6}, {"glass", 0.2}});
  d.truth.texture = Pick(rng, {{"plain", 3}, {"wooden", 2}});
  d.truth.shape = "rectangular";
  d.truth.state = Pick(rng, {{"closed", 3}, {"open", 1}});
  d.truth.lexical = Pick(rng, {{"door", 2}, {"entrance", 0.6}, {"sliding", 0.2}});
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float w = std::min(wall_space - 0.1F, rng.UniformF(0.78F, 0.95F));
  const float h = rng.UniformF(2.0F, 2.12F);
  Parts b(d.parts);
  const Rgb frame = Shade(c, 0.92F);
  b.Box(-0.5F * w - 0.03F, 0.0F, 0, 0.06F, 0.06F, h + 0.04F, frame, kAllFaces & ~kBottom & ~kYMinus, true);
  b.Box(0.5F * w + 0.03F, 0.0F, 0, 0.06F, 0.06F, h + 0.04F, frame, kAllFaces & ~kBottom & ~kYMinus, true);
  b.Box(0, 0.0F, h, w + 0.12F, 0.06F, 0.05F, frame, kAllFaces & ~kYMinus, true);
  if (d.truth.state == "open") {
    // The leaf swung open by 70-90 degrees about the hinge at x = -w/2.
    const float a = rng.UniformF(1.2F, 1.55F);
    Primitive& leaf = b.Box(0, 0, 0, w, 0.04F, h, c, kAllFaces & ~kBottom, true);
    leaf.yaw = a;
    leaf.center = Eigen::Vector3f(-0.5F * w + 0.5F * w * std::cos(a), 0.5F * w * std::sin(a), 0.5F * h);
    // The opening shows the wall plane; a dark gap stands for the room behind.
    b.Box(0, -0.05F, 0, w, 0.01F, h, Shade(c, 0.25F), kYPlus).density_scale = 0.3F;
  } else {
    b.Box(0, 0.0F, 0, w, 0.04F, h, c, kAllFaces & ~kBottom & ~kYMinus, true);
    b.Cylinder(0.5F * w - 0.08F, 0.04F, 1.0F, 0.02F, 0.02F, 0.05F, Tint("silver", rng), kSide | kTop).tilt = 1.57F;
  }
  d.bounds = PartsBounds(d.parts);
  d.attributes = AnnotateAttributes(d.truth, "", rng);
  d.movable = false;
  return d;
}

ObjectDesign BuildWindow(float wall_space, float room_height, Rng& rng) {
  ObjectDesign d;
  d.label = Label::kWindow;
  d.truth.color = Pick(rng, {{"white", 8}, {"brown", 1.5}, {"grey", 1}, {"black", 0.4}});
  d.truth.material = Pick(rng, {{"glass", 5}, {"wooden", 1}, {"plastic", 1}});
  d.truth.texture = Pick(rng, {{"transparent", 3}, {"plain", 1}});
  d.truth.shape = "rectangular";
  d.truth.state = Pick(rng, {{"closed", 5}, {"open", 0.6}});
  d.truth.lexical = Pick(rng, {{"window", 2}, {"glass", 0.5}});
  const Rgb c = Tint(d.truth.color, rng, 8.0F);
  const float w = std::min(wall_space - 0.2F, rng.UniformF(0.7F, 1.8F));
  const float h = std::min(room_height - 1.2F, rng.UniformF(0.9F, 1.5F));
  const float sill = rng.UniformF(0.75F, 1.0F);
  const float f = rng.UniformF(0.05F, 0.08F);
  Parts b(d.parts);
  b.Box(0, -0.02F, sill, w, 0.06F, f, c, kYPlus | kTop, true);
  b.Box(0, -0.02F, sill + h - f, w, 0.06F, f, c, kYPlus | kBottom, true);
  b.Box(-0.5F * w + 0.5F * f, -0.02F, sill, f, 0.06F, h, c, kYPlus | kXPlus, true);
  b.Box(0.5F * w - 0.5F * f, -0.02F, sill, f, 0.06F, h, c, kYPlus | kXMinus, true);
  if (w > 1.1F) b.Box(0, -0.02F, sill, 0.05F, 0.05F, h, c, kYPlus | kXMinus | kXPlus, true);
  b.Box(0, -0.03F, sill, w, 0.02F, h, Tint("grey", rng, 10.0F), kYPlus, true).density_scale = 0.12F;
  b.Box(0, 0.06F, sill - 0.03F, w + 0.1F, 0.14F, 0.03F, c, kYPlus | kTop | kBottom, true);
  d.bounds = PartsBounds(d.parts);
  d.surfaces.push_back({{0, 0.07F}, {0.5F * w - 0.02F, 0.05F}, sill, 0.5F, false});
  d.attributes = AnnotateAttributes(d.truth, "", rng);
  d.movable = false;
  return d;
}

}  // namespace sgalign::generator

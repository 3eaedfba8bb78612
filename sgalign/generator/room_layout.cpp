#include "sgalign/generator/room_layout.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <unordered_map>

#include "sgalign/core/predicates.h"

namespace sgalign::generator {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

int Pred(std::string_view name) { return PredicateIndex(name).value_or(0); }

// ---- footprints -----------------------------------------------------------------------------

struct Footprint {
  Eigen::Vector2f center;
  Eigen::Vector2f half;
  Eigen::Vector2f u;  // local x axis
  Eigen::Vector2f v;  // local y axis
  float zmin = 0;
  float zmax = 0;
};

Footprint FootprintOf(const ObjectDesign& d, const Eigen::Isometry3f& pose, float shrink) {
  Footprint f;
  const Eigen::Vector3f c = pose * Eigen::Vector3f(d.bounds.center().x(), d.bounds.center().y(), 0.0F);
  f.center = c.head<2>();
  const Eigen::Vector3f s = d.bounds.sizes();
  f.half = Eigen::Vector2f(std::max(0.005F, 0.5F * s.x() - shrink), std::max(0.005F, 0.5F * s.y() - shrink));
  f.u = pose.linear().col(0).head<2>().normalized();
  f.v = pose.linear().col(1).head<2>().normalized();
  f.zmin = pose.translation().z() + d.bounds.min().z();
  f.zmax = pose.translation().z() + d.bounds.max().z();
  return f;
}

float ProjectRadius(const Footprint& f, const Eigen::Vector2f& axis) {
  return f.half.x() * std::abs(f.u.dot(axis)) + f.half.y() * std::abs(f.v.dot(axis));
}

bool Overlaps(const Footprint& a, const Footprint& b) {
  if (a.zmin >= b.zmax - 1e-3F || b.zmin >= a.zmax - 1e-3F) return false;
  const Eigen::Vector2f d = b.center - a.center;
  for (const Eigen::Vector2f& axis : {a.u, a.v, b.u, b.v}) {
    if (std::abs(d.dot(axis)) > ProjectRadius(a, axis) + ProjectRadius(b, axis)) return false;
  }
  return true;
}

std::array<Eigen::Vector2f, 4> Corners(const Footprint& f) {
  return {f.center + f.u * f.half.x() + f.v * f.half.y(), f.center - f.u * f.half.x() + f.v * f.half.y(),
          f.center + f.u * f.half.x() - f.v * f.half.y(), f.center - f.u * f.half.x() - f.v * f.half.y()};
}

bool IsFlatCover(Label l) { return l == Label::kRug; }
bool IgnoredForCollisions(Label l) {
  return l == Label::kWall || l == Label::kFloor || l == Label::kCeiling;
}

Eigen::Isometry3f YawPose(float x, float y, float z, float yaw) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(x, y, z);
  return pose;
}

float YawOf(const Eigen::Isometry3f& pose) {
  return std::atan2(pose.linear()(1, 0), pose.linear()(0, 0));
}

// ---- wall sides -------------------------------------------------------------------------------

struct WallSide {
  Eigen::Vector2f start;
  Eigen::Vector2f dir;
  Eigen::Vector2f normal;
  float length;
  float yaw;
};

WallSide SideOf(const Room& room, int side) {
  const float w = room.width;
  const float d = room.depth;
  switch (side) {
    case 0: return {{0, 0}, {1, 0}, {0, 1}, w, 0.0F};
    case 1: return {{w, 0}, {0, 1}, {-1, 0}, d, 0.5F * kPi};
    case 2: return {{w, d}, {-1, 0}, {0, -1}, w, kPi};
    default: return {{0, d}, {0, -1}, {1, 0}, d, -0.5F * kPi};
  }
}

struct WallSegment {
  int side;
  float s0, s1;
  std::int32_t id;
};

// ---- the layout under construction -------------------------------------------------------------

class Layout {
 public:
  Layout(Room& room, Rng& rng) : room_(room), rng_(rng) {}

  int remaining = 0;  // objects still to place (the count drawn for the room)
  LayoutParams params;

  std::int32_t Add(PlacedObject o) {
    o.id = next_id_++;
    room_.objects.push_back(std::move(o));
    --remaining;
    return room_.objects.back().id;
  }
  PlacedObject* Get(std::int32_t id) {
    for (auto& o : room_.objects) {
      if (o.id == id) return &o;
    }
    return nullptr;
  }
  Room& room() { return room_; }
  Rng& rng() { return rng_; }
  std::vector<WallSegment>& walls() { return walls_; }
  std::vector<Footprint>& keep_out() { return keep_out_; }

  bool Fits(const PlacedObject& cand, std::int32_t ignore_a = 0, std::int32_t ignore_b = 0) const {
    const Footprint f = FootprintOf(*cand.design, cand.pose, 0.01F);
    // Doors and windows sit in the wall plane, their frames reach into the wall.
    const float tol = cand.design->label == Label::kDoor || cand.design->label == Label::kWindow ? 0.12F : 0.02F;
    for (const auto& c : Corners(f)) {
      if (c.x() < -tol || c.y() < -tol || c.x() > room_.width + tol || c.y() > room_.depth + tol) return false;
    }
    if (f.zmax > room_.height + 0.01F || f.zmin < -0.01F) return false;
    const bool cover = IsFlatCover(cand.design->label);
    for (const auto& k : keep_out_) {
      if (!cover && Overlaps(f, k)) return false;
    }
    for (const PlacedObject& o : room_.objects) {
      if (o.id == ignore_a || o.id == ignore_b || IgnoredForCollisions(o.design->label)) continue;
      if (IsFlatCover(o.design->label) != cover) continue;
      if (Overlaps(f, FootprintOf(*o.design, o.pose, 0.01F))) return false;
    }
    return true;
  }

  std::int32_t WallAt(int side, float s) const {
    for (const auto& w : walls_) {
      if (w.side == side && s >= w.s0 - 1e-3F && s <= w.s1 + 1e-3F) return w.id;
    }
    return 0;
  }

  // Puts the design against wall `side` at position s along it (its back touching the wall).
  PlacedObject AgainstWallPose(const DesignPtr& design, int side, float s, float mount_z, float gap) const {
    const WallSide ws = SideOf(room_, side);
    const Eigen::Vector2f p = ws.start + ws.dir * s + ws.normal * (-design->bounds.min().y() + gap);
    PlacedObject o;
    o.design = design;
    o.label = design->label;
    o.pose = YawPose(p.x(), p.y(), mount_z, ws.yaw);
    o.wall_side = side;
    return o;
  }

  // Tries random positions along the walls; `side` < 0 means any side. Floor-standing objects
  // (mount_z == 0) stand on the floor; others hang on / are attached to the wall.
  std::int32_t PlaceAgainstWall(const DesignPtr& design, int side, float mount_z, int predicate, int tries = 24,
                                float s_fixed = -1.0F) {
    const float w = design->bounds.sizes().x();
    for (int t = 0; t < tries; ++t) {
      const int k = side >= 0 ? side : rng_.UniformInt(0, 3);
      const WallSide ws = SideOf(room_, k);
      if (ws.length < w + 0.04F) continue;
      const float s = s_fixed >= 0 ? s_fixed : rng_.UniformF(0.5F * w + 0.02F, ws.length - 0.5F * w - 0.02F);
      PlacedObject o = AgainstWallPose(design, k, s, mount_z, 0.005F);
      if (!Fits(o)) continue;
      if (mount_z <= 0.0F && predicate == 0) {
        o.support_id = floor_id;
        o.support_predicate = Pred("standing on");
      } else {
        o.support_id = WallAt(k, s);
        o.support_predicate = predicate;
      }
      return Add(o);
    }
    return 0;
  }

  std::int32_t PlaceFree(const DesignPtr& design, float x, float y, float yaw) {
    PlacedObject o;
    o.design = design;
    o.label = design->label;
    o.pose = YawPose(x, y, 0.0F, yaw);
    if (!Fits(o)) return 0;
    o.support_id = floor_id;
    o.support_predicate = IsFlatCover(design->label) ? Pred("lying on") : Pred("standing on");
    return Add(o);
  }

  std::int32_t PlaceFreeRandom(const DesignPtr& design, int tries = 24, float margin = 0.2F) {
    for (int t = 0; t < tries; ++t) {
      const float x = rng_.UniformF(margin, std::max(margin + 0.01F, room_.width - margin));
      const float y = rng_.UniformF(margin, std::max(margin + 0.01F, room_.depth - margin));
      if (std::int32_t id = PlaceFree(design, x, y, rng_.UniformF(0.0F, 2.0F * kPi))) return id;
    }
    return 0;
  }

  // Near an anchor object, on the floor, in a ring around it.
  std::int32_t PlaceNear(const DesignPtr& design, std::int32_t anchor_id, float max_gap, int tries = 16) {
    const PlacedObject* anchor = Get(anchor_id);
    if (anchor == nullptr) return 0;
    const Footprint fa = FootprintOf(*anchor->design, anchor->pose, 0.0F);
    const float r = fa.half.norm() + 0.5F * design->bounds.sizes().head<2>().norm();
    for (int t = 0; t < tries; ++t) {
      const float a = rng_.UniformF(0.0F, 2.0F * kPi);
      const float dist = r + rng_.UniformF(0.02F, max_gap);
      const Eigen::Vector2f p = fa.center + dist * Eigen::Vector2f(std::cos(a), std::sin(a));
      if (std::int32_t id = PlaceFree(design, p.x(), p.y(), rng_.UniformF(0.0F, 2.0F * kPi))) return id;
    }
    return 0;
  }

  std::int32_t PlaceOnSurface(const DesignPtr& design, std::int32_t support_id, int surface, int tries = 12,
                              float v_lo = -1.0F, float v_hi = 1.0F, bool align = false) {
    const PlacedObject* support = Get(support_id);
    if (support == nullptr || surface < 0 ||
        surface >= static_cast<int>(support->design->surfaces.size())) {
      return 0;
    }
    const SupportSurface& s = support->design->surfaces[static_cast<std::size_t>(surface)];
    const Eigen::Vector3f size = design->bounds.sizes();
    if (size.z() > s.clearance + 0.02F) return 0;
    if (std::max(size.x(), size.y()) > 2.2F * std::max(s.half.x(), s.half.y()) + 0.1F) return 0;
    for (int t = 0; t < tries; ++t) {
      const float yaw = align ? rng_.UniformF(-0.15F, 0.15F) : rng_.UniformF(0.0F, 2.0F * kPi);
      const float u = rng_.UniformF(-1.0F, 1.0F);
      const float v = rng_.UniformF(v_lo, v_hi);
      PlacedObject o;
      o.design = design;
      o.label = design->label;
      o.pose = PoseOnSurface(*support, surface, *design, u, v, yaw);
      // The footprint must stay on the surface (a small overhang is allowed for soft things).
      const Footprint f = FootprintOf(*design, o.pose, s.soft ? 0.05F : 0.0F);
      const Eigen::Isometry3f surf_pose = support->pose;
      bool inside = true;
      for (const auto& c : Corners(f)) {
        const Eigen::Vector3f local = surf_pose.inverse() * Eigen::Vector3f(c.x(), c.y(), 0.0F);
        const Eigen::Vector2f q = local.head<2>() - s.center;
        if (std::abs(q.x()) > s.half.x() + 0.04F || std::abs(q.y()) > s.half.y() + 0.04F) {
          inside = false;
          break;
        }
      }
      if (!inside || !Fits(o, support_id)) continue;
      o.support_id = support_id;
      o.surface_index = surface;
      o.support_predicate = RestingPredicate(*design, *support->design, rng_);
      return Add(o);
    }
    return 0;
  }

  // A random support surface suitable for a small design: hard surfaces for most, soft ones
  // (beds, sofas, armchairs) for soft things.
  std::int32_t PlaceOnAnySurface(const DesignPtr& design, bool allow_soft, bool allow_hard, int tries = 3) {
    struct Candidate {
      std::int32_t id;
      int surface;
    };
    std::vector<Candidate> candidates;
    std::vector<double> weights;
    for (const PlacedObject& o : room_.objects) {
      for (std::size_t k = 0; k < o.design->surfaces.size(); ++k) {
        const SupportSurface& s = o.design->surfaces[k];
        if ((s.soft && !allow_soft) || (!s.soft && !allow_hard)) continue;
        const float z = o.pose.translation().z() + s.height;
        if (z > 2.0F || o.design->label == Label::kWindow) continue;
        candidates.push_back({o.id, static_cast<int>(k)});
        weights.push_back(4.0 * s.half.x() * s.half.y() + 0.05);
      }
    }
    for (int t = 0; t < tries && !candidates.empty(); ++t) {
      const Candidate& c = candidates[rng_.Weighted(weights)];
      if (std::int32_t id = PlaceOnSurface(design, c.id, c.surface, 6)) return id;
    }
    return 0;
  }

  std::int32_t floor_id = 0;
  std::int32_t ceiling_id = 0;
  std::int32_t door_side = -1;

 private:
  Room& room_;
  Rng& rng_;
  std::int32_t next_id_ = 1;
  std::vector<WallSegment> walls_;
  std::vector<Footprint> keep_out_;
};

DesignPtr Make(Layout& lay, Label label, int variant = -1, float max_w = 10.0F, float max_d = 10.0F,
               float max_h = 3.0F) {
  DesignRequest req;
  req.label = label;
  req.room = lay.room().type;
  req.variant = variant;
  req.max_width = max_w;
  req.max_depth = max_d;
  req.max_height = std::min(max_h, lay.room().height - 0.05F);
  req.room_height = lay.room().height;
  return std::make_shared<const ObjectDesign>(BuildDesign(req, lay.rng()));
}

// ---- structure --------------------------------------------------------------------------------

void BuildStructure(Layout& lay, int wall_count) {
  Room& room = lay.room();
  Rng& rng = lay.rng();
  const auto floor = std::make_shared<const ObjectDesign>(BuildFloor(room.width, room.depth, rng));
  PlacedObject f;
  f.design = floor;
  f.label = Label::kFloor;
  f.pose = YawPose(0.5F * room.width, 0.5F * room.depth, 0.0F, 0.0F);
  lay.floor_id = lay.Add(f);

  // Wall segments: every side at least one; longer sides get more (3RScan annotates walls in
  // pieces). All walls of a room share the colour.
  std::array<int, 4> segments = {1, 1, 1, 1};
  for (int extra = wall_count - 4; extra > 0; --extra) {
    std::array<double, 4> weights{};
    for (int k = 0; k < 4; ++k) {
      weights[static_cast<std::size_t>(k)] = SideOf(room, k).length / static_cast<double>(segments[static_cast<std::size_t>(k)] + 1);
    }
    ++segments[rng.Weighted(weights)];
  }
  const std::string wall_color = [&] {
    const double r = rng.Uniform();
    if (r < 0.72) return std::string("white");
    if (r < 0.82) return std::string("beige");
    if (r < 0.9) return std::string("grey");
    if (r < 0.94) return std::string("blue");
    if (r < 0.97) return std::string("green");
    return std::string("yellow");
  }();
  for (int k = 0; k < 4; ++k) {
    const WallSide ws = SideOf(room, k);
    const int n = segments[static_cast<std::size_t>(k)];
    std::vector<float> cuts = {0.0F};
    for (int i = 1; i < n; ++i) {
      cuts.push_back(ws.length * (static_cast<float>(i) + rng.UniformF(-0.25F, 0.25F)) / static_cast<float>(n));
    }
    cuts.push_back(ws.length);
    for (int i = 0; i < n; ++i) {
      const float s0 = cuts[static_cast<std::size_t>(i)];
      const float s1 = cuts[static_cast<std::size_t>(i) + 1];
      PlacedObject w;
      w.design = std::make_shared<const ObjectDesign>(BuildWall(s1 - s0, room.height, wall_color, rng));
      w.label = Label::kWall;
      const Eigen::Vector2f p = ws.start + ws.dir * (0.5F * (s0 + s1));
      w.pose = YawPose(p.x(), p.y(), 0.0F, ws.yaw);
      w.wall_side = k;
      w.support_id = lay.floor_id;
      w.support_predicate = 0;
      const std::int32_t id = lay.Add(w);
      lay.walls().push_back({k, s0, s1, id});
    }
  }
}

void AddCeiling(Layout& lay) {
  Room& room = lay.room();
  PlacedObject c;
  c.design = std::make_shared<const ObjectDesign>(BuildCeiling(room.width, room.depth, lay.rng()));
  c.label = Label::kCeiling;
  c.pose = YawPose(0.5F * room.width, 0.5F * room.depth, room.height, 0.0F);
  lay.ceiling_id = lay.Add(c);
}

void AddDoor(Layout& lay, int side) {
  Room& room = lay.room();
  Rng& rng = lay.rng();
  const WallSide ws = SideOf(room, side);
  auto design = std::make_shared<const ObjectDesign>(BuildDoor(ws.length, rng));
  const float w = design->bounds.sizes().x();
  if (ws.length < w + 0.3F) return;
  for (int t = 0; t < 12; ++t) {
    const float s = rng.UniformF(0.5F * w + 0.1F, ws.length - 0.5F * w - 0.1F);
    PlacedObject o = lay.AgainstWallPose(design, side, s, 0.0F, 0.0F);
    o.pose.translation().head<2>() = ws.start + ws.dir * s;  // set in the wall plane
    if (!lay.Fits(o)) continue;
    o.support_id = lay.WallAt(side, s);
    o.support_predicate = Pred("attached to");
    lay.Add(o);
    // Keep the swing area and the way in free.
    Footprint k;
    const Eigen::Vector2f c = ws.start + ws.dir * s + ws.normal * 0.5F;
    k.center = c;
    k.u = ws.dir;
    k.v = ws.normal;
    k.half = Eigen::Vector2f(0.5F * w + 0.1F, 0.5F);
    k.zmin = 0.0F;
    k.zmax = 2.2F;
    lay.keep_out().push_back(k);
    if (lay.door_side < 0) {
      lay.door_side = side;
      room.viewpoint = YawPose(c.x(), c.y(), 1.5F, ws.yaw);
    }
    return;
  }
}

void AddWindow(Layout& lay, int side) {
  Room& room = lay.room();
  const WallSide ws = SideOf(room, side);
  auto design = std::make_shared<const ObjectDesign>(BuildWindow(ws.length, room.height, lay.rng()));
  const float w = design->bounds.sizes().x();
  if (ws.length < w + 0.3F) return;
  for (int t = 0; t < 12; ++t) {
    const float s = lay.rng().UniformF(0.5F * w + 0.1F, ws.length - 0.5F * w - 0.1F);
    PlacedObject o = lay.AgainstWallPose(design, side, s, 0.0F, 0.0F);
    o.pose.translation().head<2>() = ws.start + ws.dir * s;
    if (!lay.Fits(o)) continue;
    o.support_id = lay.WallAt(side, s);
    o.support_predicate = Pred("attached to");
    const std::int32_t id = lay.Add(o);
    // Curtains beside the window, often a pair of identical ones.
    if (lay.remaining > 1 && lay.rng().Bernoulli(room.type == RoomType::kBathroom ? 0.15 : 0.7)) {
      auto curtain = Make(lay, Label::kCurtain, -1, std::min(0.9F, 0.5F * w + 0.3F));
      const float cw = curtain->bounds.sizes().x();
      const bool pair = lay.rng().Bernoulli(0.65);
      for (float sign : {-1.0F, 1.0F}) {
        if (!pair && sign > 0) break;
        if (lay.remaining <= 0) break;
        const float cs = s + sign * (0.5F * w + 0.5F * cw - 0.1F);
        if (cs < 0.5F * cw || cs > ws.length - 0.5F * cw) continue;
        PlacedObject c = lay.AgainstWallPose(curtain, side, cs, 0.0F, 0.06F);
        if (!lay.Fits(c, id)) continue;
        c.support_id = lay.WallAt(side, cs);
        c.support_predicate = Pred("hanging on");
        lay.Add(c);
      }
    }
    return;
  }
}

// ---- furniture groups -----------------------------------------------------------------------------

// A table with chairs around it; the chairs are identical copies most of the time.
void DiningGroup(Layout& lay, int chairs, int table_variant, bool against_wall) {
  Rng& rng = lay.rng();
  Room& room = lay.room();
  auto table = Make(lay, Label::kTable, table_variant, room.width - 1.4F, room.depth - 1.4F);
  std::int32_t table_id = 0;
  if (against_wall) {
    table_id = lay.PlaceAgainstWall(table, -1, 0.0F, 0);
  }
  for (int t = 0; t < 20 && table_id == 0; ++t) {
    const float x = rng.UniformF(0.3F * room.width, 0.7F * room.width);
    const float y = rng.UniformF(0.3F * room.depth, 0.7F * room.depth);
    const float yaw = rng.Bernoulli(0.8) ? 0.5F * kPi * static_cast<float>(rng.UniformInt(0, 3)) : rng.UniformF(0.0F, kPi);
    table_id = lay.PlaceFree(table, x, y, yaw);
  }
  if (table_id == 0) return;
  const PlacedObject table_obj = *lay.Get(table_id);
  const bool identical = rng.Bernoulli(0.85);
  DesignPtr chair = Make(lay, rng.Bernoulli(0.07) ? Label::kStool : Label::kChair, rng.Bernoulli(0.85) ? 0 : -1);
  const Eigen::Vector3f ts = table->bounds.sizes();
  const float cd = chair->bounds.sizes().y();
  // Seats along the long sides first, then the ends.
  struct Seat {
    Eigen::Vector2f local;
    float yaw;
  };
  std::vector<Seat> seats;
  const bool round = table->truth.shape == "round";
  if (round) {
    const int n = std::max(2, chairs);
    const float r = 0.5F * ts.x() + 0.5F * cd + 0.04F;
    for (int k = 0; k < n; ++k) {
      const float a = 2.0F * kPi * static_cast<float>(k) / static_cast<float>(n);
      seats.push_back({{r * std::cos(a), r * std::sin(a)}, a + 0.5F * kPi});
    }
  } else {
    const int per_side = ts.x() > 1.3F ? 2 : 1;
    for (int side = 0; side < 2; ++side) {
      for (int k = 0; k < per_side; ++k) {
        const float x = per_side == 1 ? 0.0F : (k == 0 ? -0.25F : 0.25F) * ts.x();
        const float y = (side == 0 ? -1.0F : 1.0F) * (0.5F * ts.y() + 0.5F * cd + 0.04F);
        seats.push_back({{x, y}, side == 0 ? 0.0F : kPi});
      }
    }
    seats.push_back({{-(0.5F * ts.x() + 0.5F * cd + 0.04F), 0.0F}, -0.5F * kPi});
    seats.push_back({{0.5F * ts.x() + 0.5F * cd + 0.04F, 0.0F}, 0.5F * kPi});
  }
  const float table_yaw = YawOf(table_obj.pose);
  const Eigen::Vector2f tc = table_obj.pose.translation().head<2>();
  const Eigen::Rotation2Df rot(table_yaw);
  int placed = 0;
  for (const Seat& seat : seats) {
    if (placed >= chairs || lay.remaining <= 0) break;
    if (!identical) chair = Make(lay, Label::kChair);
    // The chair's front (+y) faces the table; slightly irregular, as people leave them.
    const Eigen::Vector2f p = tc + rot * seat.local + Eigen::Vector2f(rng.UniformF(-0.05F, 0.05F), rng.UniformF(-0.05F, 0.05F));
    const float yaw = table_yaw + seat.yaw + rng.UniformF(-0.15F, 0.15F);
    if (lay.PlaceFree(chair, p.x(), p.y(), yaw) != 0) ++placed;
  }
}

void DeskStation(Layout& lay, const DesignPtr& desk, const DesignPtr& chair, const DesignPtr& monitor,
                 int side) {
  Rng& rng = lay.rng();
  const std::int32_t desk_id = lay.PlaceAgainstWall(desk, side, 0.0F, 0);
  if (desk_id == 0) return;
  const PlacedObject d = *lay.Get(desk_id);
  if (lay.remaining > 0 && monitor) {
    lay.PlaceOnSurface(monitor, desk_id, 0, 8, -0.8F, -0.2F, true);
  }
  if (lay.remaining > 0 && chair) {
    const Eigen::Vector3f front = d.pose.linear().col(1);
    const Eigen::Vector3f c = d.pose.translation() + front * (0.5F * desk->bounds.sizes().y() + 0.5F * chair->bounds.sizes().y() + rng.UniformF(0.02F, 0.25F));
    lay.PlaceFree(chair, c.x(), c.y(), YawOf(d.pose) + kPi + rng.UniformF(-0.4F, 0.4F));
  }
}

void BedGroup(Layout& lay) {
  Rng& rng = lay.rng();
  auto bed = Make(lay, Label::kBed);
  const std::int32_t bed_id = lay.PlaceAgainstWall(bed, -1, 0.0F, 0, 40);
  if (bed_id == 0) return;
  const PlacedObject b = *lay.Get(bed_id);
  // Identical pillows at the head end.
  const int pillows = rng.UniformInt(2, bed->bounds.sizes().x() > 1.3F ? 6 : 4);
  auto pillow = Make(lay, Label::kPillow);
  for (int k = 0; k < pillows && lay.remaining > 0; ++k) {
    if (!rng.Bernoulli(0.85)) pillow = Make(lay, Label::kPillow);
    lay.PlaceOnSurface(pillow, bed_id, 0, 10, -1.0F, -0.65F, true);
  }
  if (lay.remaining > 0 && rng.Bernoulli(0.45)) {
    lay.PlaceOnSurface(Make(lay, Label::kBlanket, -1, bed->bounds.sizes().x() - 0.1F, 1.2F), bed_id, 0, 8, 0.0F, 0.6F, true);
  }
  if (lay.remaining > 0 && rng.Bernoulli(0.3)) lay.PlaceOnSurface(Make(lay, Label::kClothes), bed_id, 0, 6);
  // Nightstands either side of the head, identical, with identical lamps.
  auto stand = Make(lay, Label::kNightstand);
  auto lamp = Make(lay, Label::kLamp, 0);
  const bool lamps = rng.Bernoulli(0.6);
  const int stands = rng.Bernoulli(0.55) ? 2 : 1;
  const WallSide ws = SideOf(lay.room(), b.wall_side);
  const float s_bed = (b.pose.translation().head<2>() - ws.start).dot(ws.dir);
  for (int k = 0; k < stands && lay.remaining > 0; ++k) {
    const float sign = (k == 0) == rng.Bernoulli(0.5) ? -1.0F : 1.0F;
    const float s = s_bed + sign * (0.5F * bed->bounds.sizes().x() + 0.5F * stand->bounds.sizes().x() + 0.06F);
    if (s < 0.3F || s > ws.length - 0.3F) continue;
    const std::int32_t sid = lay.PlaceAgainstWall(stand, b.wall_side, 0.0F, 0, 1, s);
    if (sid != 0 && lamps && lay.remaining > 0) lay.PlaceOnSurface(lamp, sid, 0, 8);
  }
}

void SofaGroup(Layout& lay) {
  Rng& rng = lay.rng();
  auto sofa = Make(lay, Label::kSofa);
  const std::int32_t sofa_id = lay.PlaceAgainstWall(sofa, -1, 0.0F, 0, 40);
  if (sofa_id == 0) return;
  const PlacedObject s = *lay.Get(sofa_id);
  const int pillows = rng.UniformInt(2, 6);
  auto pillow = Make(lay, Label::kPillow);
  for (int k = 0; k < pillows && lay.remaining > 0; ++k) {
    if (!rng.Bernoulli(0.8)) pillow = Make(lay, Label::kPillow);
    lay.PlaceOnSurface(pillow, sofa_id, 0, 10, -1.0F, -0.3F);
  }
  const Eigen::Vector3f front = s.pose.linear().col(1);
  const float sofa_d = sofa->bounds.sizes().y();
  const Eigen::Vector3f in_front = s.pose.translation() + front * (0.5F * sofa_d + 0.75F);
  if (lay.remaining > 0 && rng.Bernoulli(0.35)) {
    auto rug = Make(lay, Label::kRug, -1, 2.4F, 1.6F);
    lay.PlaceFree(rug, in_front.x(), in_front.y(), YawOf(s.pose));
  }
  if (lay.remaining > 0 && rng.Bernoulli(0.75)) {
    auto table = Make(lay, Label::kTable, 2);
    const Eigen::Vector3f c = s.pose.translation() + front * (0.5F * sofa_d + 0.4F + 0.5F * table->bounds.sizes().y());
    const std::int32_t tid = lay.PlaceFree(table, c.x(), c.y(), YawOf(s.pose));
    if (tid != 0 && lay.remaining > 0 && rng.Bernoulli(0.5)) lay.PlaceOnSurface(Make(lay, rng.Bernoulli(0.5) ? Label::kBook : Label::kObject), tid, 0);
  }
  // Identical armchairs facing the sofa's front area.
  if (lay.remaining > 0 && rng.Bernoulli(0.35)) {
    auto armchair = Make(lay, Label::kArmchair);
    const int n = rng.Bernoulli(0.5) ? 2 : 1;
    for (int k = 0; k < n && lay.remaining > 0; ++k) {
      const float side = k == 0 ? -1.0F : 1.0F;
      const Eigen::Vector3f c = in_front + s.pose.linear().col(0) * side * (0.5F * sofa->bounds.sizes().x() + 0.3F) + front * 0.3F;
      lay.PlaceFree(armchair, c.x(), c.y(), YawOf(s.pose) - side * 0.5F * kPi + rng.UniformF(-0.3F, 0.3F));
    }
  }
  // A tv facing the sofa on the opposite wall: on a low cabinet or hanging.
  if (lay.remaining > 0 && rng.Bernoulli(0.55)) {
    const int opposite = (s.wall_side + 2) % 4;
    auto tv = Make(lay, Label::kTv);
    if (rng.Bernoulli(0.55) && lay.remaining > 1) {
      auto stand = Make(lay, Label::kCabinet, 0, 2.0F, 0.5F, 0.6F);
      const std::int32_t cid = lay.PlaceAgainstWall(stand, opposite, 0.0F, 0, 16);
      if (cid != 0) lay.PlaceOnSurface(tv, cid, 0, 10, -0.6F, 0.2F, true);
    } else {
      lay.PlaceAgainstWall(tv, opposite, lay.rng().UniformF(1.0F, 1.3F), Pred("hanging on"), 16);
    }
  }
}

void KitchenRun(Layout& lay) {
  Rng& rng = lay.rng();
  Room& room = lay.room();
  int side = rng.UniformInt(0, 3);
  if (side == lay.door_side) side = (side + 1) % 4;
  const WallSide ws = SideOf(room, side);
  auto base = Make(lay, Label::kKitchenCabinet, 0, 0.8F);
  const float bw = base->bounds.sizes().x();
  const int max_n = std::max(1, static_cast<int>((ws.length - 0.8F) / bw));
  const int n = std::min(max_n, rng.UniformInt(2, 5));
  const float run = static_cast<float>(n) * bw;
  const float s0 = rng.UniformF(0.05F, std::max(0.06F, ws.length - run - 0.05F));
  std::vector<std::int32_t> ids;
  for (int k = 0; k < n && lay.remaining > 0; ++k) {
    const float s = s0 + (static_cast<float>(k) + 0.5F) * bw;
    if (std::int32_t id = lay.PlaceAgainstWall(base, side, 0.0F, 0, 1, s)) ids.push_back(id);
  }
  if (ids.empty()) return;
  // One counter top over the run, with a sink and small things on it.
  const PlacedObject first = *lay.Get(ids.front());
  const PlacedObject last = *lay.Get(ids.back());
  const float run_len = (last.pose.translation() - first.pose.translation()).norm() + bw;
  if (lay.remaining > 0) {
    auto counter = Make(lay, Label::kCounter, -1, run_len + 0.02F, 0.64F);
    const float s_mid = 0.5F * ((first.pose.translation().head<2>() - ws.start).dot(ws.dir) + (last.pose.translation().head<2>() - ws.start).dot(ws.dir));
    PlacedObject c = lay.AgainstWallPose(counter, side, s_mid, base->bounds.max().z(), 0.005F);
    if (lay.Fits(c)) {
      c.support_id = ids.front();
      c.support_predicate = Pred("standing on");
      const std::int32_t cid = lay.Add(c);
      if (lay.remaining > 0 && rng.Bernoulli(0.95)) {
        auto sink = Make(lay, Label::kSink, 1);
        lay.PlaceOnSurface(sink, cid, 0, 10, -0.3F, 0.3F, true);
      }
      for (int k = rng.UniformInt(0, 3); k > 0 && lay.remaining > 0; --k) {
        const double r = rng.Uniform();
        const Label l = r < 0.45 ? Label::kObject : (r < 0.7 ? Label::kBottle : (r < 0.85 ? Label::kBox : Label::kPlant));
        lay.PlaceOnSurface(Make(lay, l, 0), cid, 0, 8);
      }
    }
  }
  // Identical wall cabinets above the run.
  if (lay.remaining > 0 && rng.Bernoulli(0.6)) {
    auto upper = Make(lay, Label::kKitchenCabinet, 1, bw);
    const float z = rng.UniformF(1.42F, 1.55F);
    const int m = std::min(static_cast<int>(ids.size()), rng.UniformInt(1, 4));
    for (int k = 0; k < m && lay.remaining > 0; ++k) {
      const float s = s0 + (static_cast<float>(k) + 0.5F) * bw;
      lay.PlaceAgainstWall(upper, side, z, Pred("attached to"), 1, s);
    }
  }
  if (lay.remaining > 0 && rng.Bernoulli(0.6)) {
    lay.PlaceAgainstWall(Make(lay, Label::kRefrigerator), -1, 0.0F, 0, 20);
  }
}

void Bathroom(Layout& lay) {
  Rng& rng = lay.rng();
  Room& room = lay.room();
  if (room.width * room.depth > 4.2F && rng.Bernoulli(0.6)) {
    lay.PlaceAgainstWall(Make(lay, Label::kBathtub, -1, std::max(room.width, room.depth) - 0.1F), -1, 0.0F, 0, 30);
  }
  const std::int32_t toilet = lay.PlaceAgainstWall(Make(lay, Label::kToilet), -1, 0.0F, 0, 30);
  auto sink_design = Make(lay, Label::kSink);
  const std::int32_t sink = lay.PlaceAgainstWall(sink_design, -1, 0.0F, 0, 30);
  if (sink != 0 && rng.Bernoulli(0.3)) lay.PlaceAgainstWall(sink_design, lay.Get(sink)->wall_side, 0.0F, 0, 12);
  if (sink != 0 && lay.remaining > 0 && rng.Bernoulli(0.75)) {
    const PlacedObject s = *lay.Get(sink);
    const WallSide ws = SideOf(room, s.wall_side);
    const float pos = (s.pose.translation().head<2>() - ws.start).dot(ws.dir);
    lay.PlaceAgainstWall(Make(lay, Label::kMirror), s.wall_side, rng.UniformF(1.05F, 1.25F), Pred("hanging on"), 3, pos);
  }
  const int towels = rng.UniformInt(1, 4);
  auto towel = Make(lay, Label::kTowel, 0);
  for (int k = 0; k < towels && lay.remaining > 0; ++k) {
    if (!rng.Bernoulli(0.7)) towel = Make(lay, Label::kTowel, 0);
    lay.PlaceAgainstWall(towel, -1, rng.UniformF(0.9F, 1.3F), Pred("hanging on"), 12);
  }
  if (toilet != 0 && lay.remaining > 0 && rng.Bernoulli(0.5)) lay.PlaceNear(Make(lay, Label::kTrashCan), toilet, 0.3F);
}

void Workstations(Layout& lay, int n) {
  Rng& rng = lay.rng();
  const bool identical = rng.Bernoulli(0.8);
  DesignPtr desk = Make(lay, Label::kDesk);
  DesignPtr chair = Make(lay, Label::kChair, 1);
  DesignPtr monitor = Make(lay, Label::kMonitor);
  for (int k = 0; k < n && lay.remaining > 0; ++k) {
    if (!identical) {
      desk = Make(lay, Label::kDesk);
      chair = Make(lay, Label::kChair, rng.Bernoulli(0.7) ? 1 : 0);
      monitor = Make(lay, Label::kMonitor);
    }
    DeskStation(lay, desk, chair, rng.Bernoulli(0.75) ? monitor : nullptr, -1);
  }
}

// ---- fillers --------------------------------------------------------------------------------------

struct FillerWeight {
  Label label;
  double weight;
};

std::vector<FillerWeight> FillerWeights(RoomType type) {
  using L = Label;
  // Base shares (per filler slot), then room-specific boosts. The generic "object" clutter and
  // the boxes are the biggest groups, as in 3RScan. Set so that the label shares over thousands
  // of rooms (placement failures included) come close to the real ones of benchmark.md.
  std::vector<FillerWeight> w = {
      {L::kObject, 64}, {L::kBox, 14}, {L::kCabinet, 17}, {L::kShelf, 16}, {L::kLamp, 12},
      {L::kPlant, 8}, {L::kChair, 18}, {L::kTable, 14}, {L::kPicture, 2.2}, {L::kClothes, 3.5},
      {L::kTrashCan, 1.8}, {L::kBag, 0.8}, {L::kBook, 0.6}, {L::kBottle, 0.8}, {L::kBasket, 0.8},
      {L::kPillow, 16}, {L::kRadiator, 0.9}, {L::kTowel, 0.6}, {L::kRug, 0.4}, {L::kStool, 0.4},
  };
  auto boost = [&w](Label l, double factor) {
    for (auto& f : w) {
      if (f.label == l) f.weight *= factor;
    }
  };
  auto add = [&w](Label l, double weight) { w.push_back({l, weight}); };
  switch (type) {
    case RoomType::kBedroom:
      boost(L::kClothes, 1.5); boost(L::kPillow, 1.5);
      add(L::kWardrobe, 1.2); add(L::kNightstand, 0.5); add(L::kDesk, 0.5);
      break;
    case RoomType::kLivingRoom:
      boost(L::kPlant, 1.5); boost(L::kPillow, 1.8); boost(L::kLamp, 1.3); boost(L::kPicture, 1.4);
      add(L::kArmchair, 0.4); add(L::kTv, 0.4);
      break;
    case RoomType::kKitchen:
      boost(L::kBottle, 3.0); boost(L::kChair, 1.3); boost(L::kBox, 0.8); boost(L::kShelf, 0.8);
      add(L::kKitchenCabinet, 1.0); add(L::kStool, 0.6);
      break;
    case RoomType::kOffice:
      boost(L::kBox, 1.5); boost(L::kShelf, 1.4); boost(L::kCabinet, 1.3); boost(L::kBook, 2.0);
      boost(L::kClothes, 0.3);
      add(L::kDesk, 0.8); add(L::kMonitor, 0.6);
      break;
    case RoomType::kBathroom:
      boost(L::kTowel, 14.0); boost(L::kBottle, 3.0); boost(L::kCabinet, 0.8); boost(L::kChair, 0.1);
      boost(L::kTable, 0.05); boost(L::kLamp, 0.3); boost(L::kPlant, 0.4); boost(L::kBag, 0.3);
      boost(L::kBook, 0.1); boost(L::kBasket, 2.0); boost(L::kRug, 3.0); boost(L::kShelf, 1.0);
      add(L::kMirror, 0.4);
      break;
    case RoomType::kCorridor:
      boost(L::kClothes, 1.5); boost(L::kBag, 1.5); boost(L::kCabinet, 1.4); boost(L::kTable, 0.3);
      boost(L::kChair, 0.4); boost(L::kPicture, 1.5);
      add(L::kMirror, 0.5); add(L::kWardrobe, 0.4);
      break;
    case RoomType::kCount: break;
  }
  return w;
}

// Places one filler of the given label wherever such a thing goes. Returns success.
bool PlaceFiller(Layout& lay, Label label) {
  Rng& rng = lay.rng();
  const float h = lay.room().height;
  switch (label) {
    case Label::kPicture:
      return lay.PlaceAgainstWall(Make(lay, label), -1, rng.UniformF(1.1F, 1.6F), Pred("hanging on"), 16) != 0;
    case Label::kMirror:
      return lay.PlaceAgainstWall(Make(lay, label), -1, rng.UniformF(1.0F, 1.3F), Pred("hanging on"), 16) != 0;
    case Label::kTowel:
      if (rng.Bernoulli(0.3)) return lay.PlaceOnAnySurface(Make(lay, label, 1), false, true) != 0;
      return lay.PlaceAgainstWall(Make(lay, label, 0), -1, rng.UniformF(0.9F, 1.4F), Pred("hanging on"), 16) != 0;
    case Label::kRadiator:
      return lay.PlaceAgainstWall(Make(lay, label), -1, 0.0F, Pred("attached to"), 16) != 0;
    case Label::kTv:
      if (rng.Bernoulli(0.5)) return lay.PlaceAgainstWall(Make(lay, label), -1, rng.UniformF(1.0F, 1.4F), Pred("hanging on"), 16) != 0;
      return lay.PlaceOnAnySurface(Make(lay, label), false, true) != 0;
    case Label::kMonitor:
      return lay.PlaceOnAnySurface(Make(lay, label), false, true) != 0;
    case Label::kShelf: {
      if (rng.Bernoulli(0.3)) {
        return lay.PlaceAgainstWall(Make(lay, label, 1), -1, rng.UniformF(1.0F, 1.7F), Pred("attached to"), 16) != 0;
      }
      const std::int32_t id = lay.PlaceAgainstWall(Make(lay, label, 0), -1, 0.0F, 0, 24);
      if (id == 0) return false;
      // Things on the boards: books, boxes, clutter; identical boxes side by side sometimes.
      const PlacedObject* s = lay.Get(id);
      const int boards = static_cast<int>(s->design->surfaces.size());
      for (int k = rng.UniformInt(0, 3); k > 0 && lay.remaining > 0; --k) {
        const double r = rng.Uniform();
        const Label l = r < 0.5 ? Label::kObject : (r < 0.75 ? Label::kBook : (r < 0.9 ? Label::kBox : Label::kPlant));
        lay.PlaceOnSurface(Make(lay, l, l == Label::kBook ? 1 : 0), id, rng.UniformInt(0, boards - 1), 6);
      }
      return true;
    }
    case Label::kCabinet: {
      const bool tall = rng.Bernoulli(0.25);
      const std::int32_t id = lay.PlaceAgainstWall(Make(lay, label, tall ? 1 : 0), -1, 0.0F, 0, 24);
      if (id == 0) return false;
      // Identical cabinets in a row.
      if (lay.remaining > 0 && rng.Bernoulli(0.3)) {
        const PlacedObject c = *lay.Get(id);
        const WallSide ws = SideOf(lay.room(), c.wall_side);
        const float s = (c.pose.translation().head<2>() - ws.start).dot(ws.dir) + (rng.Bernoulli(0.5) ? 1.0F : -1.0F) * (c.design->bounds.sizes().x() + 0.01F);
        lay.PlaceAgainstWall(c.design, c.wall_side, 0.0F, 0, 1, s);
      }
      return true;
    }
    case Label::kWardrobe: case Label::kRefrigerator: case Label::kNightstand:
      return lay.PlaceAgainstWall(Make(lay, label), -1, 0.0F, 0, 24) != 0;
    case Label::kKitchenCabinet:
      return lay.PlaceAgainstWall(Make(lay, label, 0), -1, 0.0F, 0, 24) != 0;
    case Label::kDesk: {
      DeskStation(lay, Make(lay, Label::kDesk), rng.Bernoulli(0.7) ? Make(lay, Label::kChair, 1) : nullptr,
                  rng.Bernoulli(0.4) ? Make(lay, Label::kMonitor) : nullptr, -1);
      return true;
    }
    case Label::kTable: {
      const int variant = static_cast<int>(rng.Weighted(std::array<double, 4>{0.35, 0.15, 0.2, 0.3}));
      auto t = Make(lay, label, variant, 1.6F, 1.0F);
      const std::int32_t id = rng.Bernoulli(0.5) ? lay.PlaceAgainstWall(t, -1, 0.0F, 0, 12) : lay.PlaceFreeRandom(t, 12, 0.6F);
      if (id != 0 && lay.remaining > 0 && rng.Bernoulli(0.5)) lay.PlaceOnSurface(Make(lay, Label::kObject), id, 0);
      return id != 0;
    }
    case Label::kChair: case Label::kStool: case Label::kArmchair: {
      auto c = Make(lay, label);
      if (rng.Bernoulli(0.5)) return lay.PlaceAgainstWall(c, -1, 0.0F, 0, 16) != 0;
      return lay.PlaceFreeRandom(c, 16, 0.4F) != 0;
    }
    case Label::kLamp: {
      const double r = rng.Uniform();
      if (r < 0.55) return lay.PlaceOnAnySurface(Make(lay, label, 0), false, true) != 0;
      if (r < 0.8) return lay.PlaceAgainstWall(Make(lay, label, 1), -1, 0.0F, 0, 16) != 0 ||
                          lay.PlaceFreeRandom(Make(lay, label, 1), 8) != 0;
      auto lamp = Make(lay, label, 2);
      PlacedObject o;
      o.design = lamp;
      o.label = label;
      o.pose = YawPose(rng.UniformF(0.3F, 0.7F) * lay.room().width, rng.UniformF(0.3F, 0.7F) * lay.room().depth,
                       h - lamp->bounds.max().z(), 0.0F);
      if (!lay.Fits(o)) return false;
      o.support_id = lay.ceiling_id;
      o.support_predicate = Pred("hanging on");
      return lay.ceiling_id != 0 && lay.Add(o) != 0;
    }
    case Label::kClothes:
      if (rng.Bernoulli(0.25)) return lay.PlaceAgainstWall(Make(lay, label, 1), -1, rng.UniformF(1.0F, 1.2F), Pred("hanging on"), 12) != 0;
      if (rng.Bernoulli(0.5)) return lay.PlaceOnAnySurface(Make(lay, label), true, true) != 0;
      return lay.PlaceFreeRandom(Make(lay, label), 12) != 0;
    case Label::kPillow:
      return lay.PlaceOnAnySurface(Make(lay, label), true, false) != 0;
    case Label::kPlant:
      if (rng.Bernoulli(0.45)) return lay.PlaceOnAnySurface(Make(lay, label, 0), false, true) != 0;
      return lay.PlaceAgainstWall(Make(lay, label, 1), -1, 0.0F, 0, 12) != 0 || lay.PlaceFreeRandom(Make(lay, label, 1), 8) != 0;
    case Label::kRug:
      return lay.PlaceFreeRandom(Make(lay, label, -1, 2.0F, 1.5F), 12, 0.5F) != 0;
    case Label::kTrashCan:
      if (rng.Bernoulli(0.5)) return lay.PlaceAgainstWall(Make(lay, label), -1, 0.0F, 0, 12) != 0;
      return lay.PlaceFreeRandom(Make(lay, label), 12) != 0;
    case Label::kBox: {
      auto box = Make(lay, label);
      const double r = rng.Uniform();
      std::int32_t id = 0;
      if (r < 0.4) id = lay.PlaceOnAnySurface(box, false, true);
      if (id == 0) id = rng.Bernoulli(0.6) ? lay.PlaceAgainstWall(box, -1, 0.0F, 0, 12) : lay.PlaceFreeRandom(box, 12);
      // Stacks and rows of identical boxes.
      if (id != 0 && lay.remaining > 0 && rng.Bernoulli(0.35)) {
        const PlacedObject* b = lay.Get(id);
        if (!b->design->surfaces.empty() && rng.Bernoulli(0.5)) {
          lay.PlaceOnSurface(box, id, 0, 4, -0.2F, 0.2F, true);
        } else {
          lay.PlaceNear(box, id, 0.15F, 8);
        }
      }
      return id != 0;
    }
    default: {
      // Small things: mostly on furniture, otherwise on the floor near a wall.
      auto d = Make(lay, label, label == Label::kBook ? (rng.Bernoulli(0.5) ? 1 : 0) : -1);
      const bool soft_ok = label == Label::kBag || label == Label::kBook || label == Label::kObject;
      if (rng.Bernoulli(label == Label::kBag || label == Label::kBasket ? 0.35 : 0.8)) {
        if (lay.PlaceOnAnySurface(d, soft_ok, true) != 0) return true;
      }
      if (rng.Bernoulli(0.5)) return lay.PlaceAgainstWall(d, -1, 0.0F, 0, 8) != 0;
      return lay.PlaceFreeRandom(d, 8) != 0;
    }
  }
}

// A set of 2-6 identical copies of one design (harder benchmarks): chairs along a wall or in a
// row, cabinets side by side, boxes in a heap, pillows on one bed or sofa. Returns whether the
// first copy found a place.
bool PlaceDuplicateSet(Layout& lay) {
  Rng& rng = lay.rng();
  static constexpr std::array<Label, 4> kLabels = {Label::kChair, Label::kCabinet, Label::kBox, Label::kPillow};
  const Label label = kLabels[rng.Weighted(std::array<double, 4>{3.0, 1.5, 2.0, 1.5})];
  const int copies = rng.UniformInt(2, 6);
  const DesignPtr design = Make(lay, label, label == Label::kCabinet ? 0 : -1);
  std::int32_t first = 0;
  switch (label) {
    case Label::kChair: first = lay.PlaceFreeRandom(design, 16, 0.4F); break;
    case Label::kCabinet: first = lay.PlaceAgainstWall(design, -1, 0.0F, 0, 24); break;
    case Label::kBox:
      first = rng.Bernoulli(0.5) ? lay.PlaceAgainstWall(design, -1, 0.0F, 0, 12) : lay.PlaceFreeRandom(design, 12);
      break;
    default: first = lay.PlaceOnAnySurface(design, true, false, 4); break;
  }
  if (first == 0) return false;
  std::int32_t previous = first;
  for (int k = 1; k < copies && lay.remaining > 0; ++k) {
    const PlacedObject p = *lay.Get(previous);
    std::int32_t id = 0;
    if (label == Label::kCabinet) {
      const WallSide ws = SideOf(lay.room(), p.wall_side);
      const float s = (p.pose.translation().head<2>() - ws.start).dot(ws.dir) +
                      (rng.Bernoulli(0.5) ? 1.0F : -1.0F) * (design->bounds.sizes().x() + 0.01F);
      if (s > 0.0F) id = lay.PlaceAgainstWall(design, p.wall_side, 0.0F, 0, 1, s);
    } else if (label == Label::kPillow) {
      id = lay.PlaceOnSurface(design, p.support_id, p.surface_index, 8);
    } else {
      id = lay.PlaceNear(design, previous, label == Label::kBox ? 0.1F : 0.35F, 12);
    }
    if (id != 0) previous = id;
  }
  return true;
}

void RoomProgram(Layout& lay) {
  Rng& rng = lay.rng();
  Room& room = lay.room();
  switch (room.type) {
    case RoomType::kBedroom:
      BedGroup(lay);
      if (lay.remaining > 0 && rng.Bernoulli(0.55)) lay.PlaceAgainstWall(Make(lay, Label::kWardrobe), -1, 0.0F, 0, 24);
      if (lay.remaining > 2 && rng.Bernoulli(0.35)) Workstations(lay, 1);
      break;
    case RoomType::kLivingRoom:
      SofaGroup(lay);
      if (lay.remaining > 3 && rng.Bernoulli(0.6)) DiningGroup(lay, rng.UniformInt(3, 6), rng.Bernoulli(0.3) ? 1 : 0, false);
      break;
    case RoomType::kKitchen:
      KitchenRun(lay);
      if (lay.remaining > 2 && rng.Bernoulli(0.85)) DiningGroup(lay, rng.UniformInt(2, 6), rng.Bernoulli(0.35) ? 1 : 0, rng.Bernoulli(0.3));
      break;
    case RoomType::kOffice:
      Workstations(lay, rng.UniformInt(1, 4));
      if (lay.remaining > 3 && rng.Bernoulli(0.5)) DiningGroup(lay, rng.UniformInt(3, 6), 0, false);
      break;
    case RoomType::kBathroom:
      Bathroom(lay);
      break;
    case RoomType::kCorridor:
      if (lay.remaining > 0 && rng.Bernoulli(0.5)) lay.PlaceAgainstWall(Make(lay, Label::kCabinet, 0), -1, 0.0F, 0, 16);
      if (lay.remaining > 0 && rng.Bernoulli(0.3)) lay.PlaceAgainstWall(Make(lay, Label::kMirror), -1, 1.1F, Pred("hanging on"), 16);
      break;
    case RoomType::kCount: break;
  }
  const std::vector<FillerWeight> fillers = FillerWeights(room.type);
  std::vector<double> weights;
  for (const auto& f : fillers) weights.push_back(f.weight);
  int failures = 0;
  while (lay.remaining > 0 && failures < 90) {
    if (lay.params.duplicate_set_probability > 0.0 && rng.Bernoulli(lay.params.duplicate_set_probability)) {
      if (!PlaceDuplicateSet(lay)) ++failures;
      continue;
    }
    if (lay.params.plain_clutter_probability > 0.0 && rng.Bernoulli(lay.params.plain_clutter_probability)) {
      auto plain = Make(lay, Label::kObject, kPlainClutterVariant);
      const bool placed = (rng.Bernoulli(0.5) && lay.PlaceOnAnySurface(plain, false, true) != 0) ||
                          (rng.Bernoulli(0.5) ? lay.PlaceAgainstWall(plain, -1, 0.0F, 0, 8) != 0
                                              : lay.PlaceFreeRandom(plain, 8) != 0);
      if (!placed) ++failures;
      continue;
    }
    const Label label = fillers[rng.Weighted(weights)].label;
    if (!PlaceFiller(lay, label)) ++failures;
  }
}

struct RoomSize {
  float w_lo, w_hi, d_lo, d_hi;
  double median_scale;  // of the object count
};

RoomSize SizeFor(RoomType type) {
  switch (type) {
    case RoomType::kBedroom: return {2.8F, 4.6F, 3.0F, 5.0F, 1.0};
    case RoomType::kLivingRoom: return {3.8F, 6.5F, 3.8F, 7.0F, 1.25};
    case RoomType::kKitchen: return {2.6F, 4.8F, 2.8F, 5.0F, 1.0};
    case RoomType::kOffice: return {3.0F, 6.5F, 3.0F, 6.0F, 1.15};
    case RoomType::kBathroom: return {1.7F, 3.0F, 2.0F, 3.4F, 0.6};
    case RoomType::kCorridor: return {1.4F, 2.2F, 3.5F, 7.0F, 0.6};
    case RoomType::kCount: break;
  }
  return {3, 5, 3, 5, 1.0};
}

}  // namespace

Eigen::AlignedBox3f PlacedObject::WorldBounds() const {
  Eigen::AlignedBox3f out;
  for (int i = 0; i < 8; ++i) {
    out.extend(pose * design->bounds.corner(static_cast<Eigen::AlignedBox3f::CornerType>(i)));
  }
  return out;
}

const PlacedObject* Room::Find(std::int32_t id) const {
  for (const auto& o : objects) {
    if (o.id == id) return &o;
  }
  return nullptr;
}

std::int32_t Room::MaxId() const {
  std::int32_t m = 0;
  for (const auto& o : objects) m = std::max(m, o.id);
  return m;
}

RoomType DrawRoomType(Rng& rng) {
  static constexpr std::array<double, 6> kWeights = {0.26, 0.24, 0.15, 0.13, 0.12, 0.10};
  return static_cast<RoomType>(rng.Weighted(kWeights));
}

int DrawObjectCount(RoomType type, const LayoutParams& params, Rng& rng) {
  const double z = rng.Normal();
  const double sigma = z < 0 ? params.log_sigma_below : params.log_sigma_above;
  const double median = params.median_objects * SizeFor(type).median_scale;
  const int n = static_cast<int>(std::lround(median * std::exp(sigma * z)));
  return std::clamp(n, params.min_objects, params.max_objects);
}

Room GenerateRoom(RoomType type, const LayoutParams& params, Rng& rng) {
  Room room;
  room.type = type;
  const RoomSize size = SizeFor(type);
  const int target = DrawObjectCount(type, params, rng);
  // Bigger rooms for more objects: scale the size range with the object count.
  const float t = std::clamp(static_cast<float>(target - params.min_objects) /
                                 static_cast<float>(params.max_objects - params.min_objects), 0.0F, 1.0F);
  const float fill = std::clamp(0.25F + 0.75F * t + rng.UniformF(-0.2F, 0.2F), 0.0F, 1.0F);
  room.width = size.w_lo + (size.w_hi - size.w_lo) * fill;
  room.depth = size.d_lo + (size.d_hi - size.d_lo) * std::clamp(fill + rng.UniformF(-0.2F, 0.2F), 0.0F, 1.0F);
  if (rng.Bernoulli(0.5) && type != RoomType::kCorridor) std::swap(room.width, room.depth);
  room.height = rng.UniformF(2.4F, 2.95F);
  room.viewpoint = Eigen::Isometry3f::Identity();
  room.viewpoint.translation() = Eigen::Vector3f(0.5F * room.width, 0.4F, 1.5F);

  Layout lay(room, rng);
  lay.remaining = target;
  lay.params = params;
  // 3RScan annotates about 15% of objects as wall pieces, one floor, mostly one ceiling.
  const int walls = std::max(4, static_cast<int>(std::lround(0.105 * target + rng.Uniform(-0.8, 0.8))));
  BuildStructure(lay, walls);
  if (rng.Bernoulli(0.86)) AddCeiling(lay);
  const int doors = rng.Bernoulli(0.12) ? 0 : (rng.Bernoulli(0.04) ? 2 : 1);
  std::vector<int> sides = {0, 1, 2, 3};
  rng.Shuffle(sides);
  for (int k = 0; k < doors; ++k) AddDoor(lay, sides[static_cast<std::size_t>(k)]);
  const double window_mean = type == RoomType::kBathroom || type == RoomType::kCorridor ? 0.4 : 1.15;
  const int windows = std::min(3, rng.Poisson(window_mean));
  for (int k = 0; k < windows; ++k) {
    int side = sides[static_cast<std::size_t>((k + doors) % 4)];
    if (side == lay.door_side) side = (side + 2) % 4;
    AddWindow(lay, side);
  }
  RoomProgram(lay);

  // Ids: a random permutation of 1..N, so that ids say nothing about the kind of object.
  std::vector<std::int32_t> perm(room.objects.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<std::int32_t>(i + 1);
  rng.Shuffle(perm);
  std::unordered_map<std::int32_t, std::int32_t> remap;
  for (std::size_t i = 0; i < room.objects.size(); ++i) remap[room.objects[i].id] = perm[i];
  for (auto& o : room.objects) {
    o.id = remap[o.id];
    if (o.support_id != 0) o.support_id = remap[o.support_id];
  }
  return room;
}

bool FitsInRoom(const Room& room, const PlacedObject& candidate,
                const std::vector<std::int32_t>& ignore_ids) {
  const Footprint f = FootprintOf(*candidate.design, candidate.pose, 0.01F);
  for (const auto& c : Corners(f)) {
    if (c.x() < -0.02F || c.y() < -0.02F || c.x() > room.width + 0.02F || c.y() > room.depth + 0.02F) return false;
  }
  if (f.zmax > room.height + 0.01F) return false;
  const bool cover = IsFlatCover(candidate.design->label);
  for (const PlacedObject& o : room.objects) {
    if (IgnoredForCollisions(o.design->label) || o.id == candidate.id) continue;
    if (std::find(ignore_ids.begin(), ignore_ids.end(), o.id) != ignore_ids.end()) continue;
    if (IsFlatCover(o.design->label) != cover) continue;
    if (o.design->label == Label::kDoor || o.design->label == Label::kWindow) {
      if (Overlaps(f, FootprintOf(*o.design, o.pose, 0.0F))) return false;
      continue;
    }
    if (Overlaps(f, FootprintOf(*o.design, o.pose, 0.01F))) return false;
  }
  return true;
}

Eigen::Isometry3f PoseOnSurface(const PlacedObject& support, int surface_index,
                                const ObjectDesign& design, float u, float v, float yaw) {
  const SupportSurface& s = support.design->surfaces[static_cast<std::size_t>(surface_index)];
  const Eigen::Vector2f c = design.bounds.center().head<2>();
  // Keep the footprint inside the surface: shrink the usable rectangle by the item's half size.
  const Eigen::Vector2f item_half = 0.5F * design.bounds.sizes().head<2>();
  const float r = item_half.norm() * 0.75F;
  const Eigen::Vector2f usable(std::max(0.0F, s.half.x() - r), std::max(0.0F, s.half.y() - r));
  const Eigen::Vector2f local = s.center + Eigen::Vector2f(u * usable.x(), v * usable.y());
  Eigen::Isometry3f local_pose = YawPose(0, 0, 0, yaw);
  const Eigen::Vector2f offset = Eigen::Rotation2Df(yaw) * c;
  local_pose.translation() = Eigen::Vector3f(local.x() - offset.x(), local.y() - offset.y(), s.height - design.bounds.min().z());
  return support.pose * local_pose;
}

int RestingPredicate(const ObjectDesign& design, const ObjectDesign& support, Rng& rng) {
  switch (design.label) {
    case Label::kBook: case Label::kClothes: case Label::kTowel: case Label::kPillow:
    case Label::kBlanket: case Label::kRug:
      return Pred("lying on");
    case Label::kBag:
      return rng.Bernoulli(0.5) ? Pred("lying on") : Pred("standing on");
    case Label::kObject:
      if (support.surfaces.size() > 0 && support.surfaces.front().soft) return Pred("lying on");
      return rng.Bernoulli(0.3) ? Pred("lying on") : Pred("standing on");
    default:
      return Pred("standing on");
  }
}

void AddUnannotatedClutter(Room& room, const ClutterParams& params, Rng& rng) {
  if (params.pieces_per_m2 <= 0.0) return;
  const int pieces = rng.Poisson(params.pieces_per_m2 * static_cast<double>(room.width * room.depth));
  for (int k = 0; k < pieces; ++k) {
    for (int attempt = 0; attempt < 8; ++attempt) {
      auto design = std::make_shared<ObjectDesign>();
      design->label = Label::kObject;
      const int boxes = rng.Bernoulli(0.3) ? 2 : 1;
      for (int b = 0; b < boxes; ++b) {
        Primitive box;
        box.kind = PrimitiveKind::kBox;
        box.size = Eigen::Vector3f(rng.UniformF(params.min_size, params.max_size),
                                   rng.UniformF(params.min_size, params.max_size),
                                   rng.UniformF(0.02F, 0.6F * params.max_size));
        box.center = Eigen::Vector3f(b == 0 ? 0.0F : rng.UniformF(-0.5F, 0.5F) * box.size.x(),
                                     b == 0 ? 0.0F : rng.UniformF(-0.5F, 0.5F) * box.size.y(),
                                     0.5F * box.size.z());
        box.yaw = b == 0 ? 0.0F : rng.UniformF(0.0F, 3.14159F);
        box.faces = static_cast<std::uint8_t>(kAllFaces & ~kBottom);
        const auto grey = static_cast<std::uint8_t>(rng.UniformF(60.0F, 200.0F));
        box.color = Rgb{grey, static_cast<std::uint8_t>(grey - 10), static_cast<std::uint8_t>(grey - 20)};
        box.solid = true;
        design->parts.push_back(box);
      }
      design->bounds = PartsBounds(design->parts);
      PlacedObject candidate;
      candidate.id = -1;
      candidate.design = design;
      candidate.pose = YawPose(rng.UniformF(0.1F, room.width - 0.1F), rng.UniformF(0.1F, room.depth - 0.1F),
                               0.0F, rng.UniformF(0.0F, 6.2832F));
      if (!FitsInRoom(room, candidate, {})) continue;
      room.clutter.push_back({design->parts, candidate.pose});
      break;
    }
  }
}

}  // namespace sgalign::generator

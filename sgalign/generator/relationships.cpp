#include "sgalign/generator/relationships.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "sgalign/core/predicates.h"

namespace sgalign::generator {
namespace {

int Pred(std::string_view name) { return PredicateIndex(name).value_or(0); }

// Target shares of real 3DSSG (benchmark.md); the rest of the mass goes to the rarer predicates.
struct Share {
  const char* predicate;
  double share;
};
constexpr std::array<Share, 27> kShares = {{
    {"same color", 0.235}, {"same shape", 0.170}, {"same object type", 0.110},
    {"same texture", 0.054}, {"left", 0.054}, {"right", 0.054}, {"same material", 0.052},
    {"close by", 0.049}, {"attached to", 0.043}, {"brighter than", 0.037},
    {"darker than", 0.037}, {"front", 0.024}, {"behind", 0.024}, {"standing on", 0.023},
    {"lying on", 0.008}, {"supported by", 0.006}, {"hanging on", 0.006},
    {"higher than", 0.003}, {"lower than", 0.003}, {"bigger than", 0.002},
    {"smaller than", 0.002}, {"standing in", 0.002}, {"build in", 0.001}, {"cover", 0.001},
    {"belonging to", 0.001}, {"same state", 0.001}, {"more comfortable than", 0.001},
}};

struct ObjectFacts {
  std::int32_t id;
  Label label;
  Eigen::AlignedBox3f box;
  Eigen::Vector3f center;
  float volume;
  float luminance;
  const DesignTruth* truth;
  bool structural;
};

// A unit of selection: one or two edges that are kept or dropped together.
struct Unit {
  std::array<Relationship, 2> edges;
  int count = 1;
};

float BoxGap(const Eigen::AlignedBox3f& a, const Eigen::AlignedBox3f& b) {
  float gap2 = 0.0F;
  for (int k = 0; k < 3; ++k) {
    const float d = std::max({0.0F, a.min()[k] - b.max()[k], b.min()[k] - a.max()[k]});
    gap2 += d * d;
  }
  return std::sqrt(gap2);
}

bool Comfortable(Label l) { return l == Label::kSofa || l == Label::kArmchair || l == Label::kBed; }
bool Hard(Label l) { return l == Label::kChair || l == Label::kStool; }

}  // namespace

std::vector<Relationship> CandidateRelationships(const Room& room, const RelationshipParams& params,
                                                 Rng& rng) {
  std::vector<ObjectFacts> facts;
  facts.reserve(room.objects.size());
  for (const PlacedObject& o : room.objects) {
    ObjectFacts f;
    f.id = o.id;
    f.label = o.label;
    f.box = o.WorldBounds();
    f.center = f.box.center();
    f.volume = std::max(1e-6F, f.box.volume());
    f.luminance = Luminance(ColorByName(o.design->truth.color).rgb);
    f.truth = &o.design->truth;
    f.structural = IsStructural(o.label);
    facts.push_back(f);
  }
  std::vector<Relationship> out;
  auto add = [&out](std::int32_t s, std::int32_t o, int p) { out.push_back({s, o, p}); };

  // Support, from the placement.
  for (const PlacedObject& o : room.objects) {
    if (o.support_id == 0) continue;
    const PlacedObject* parent = room.Find(o.support_id);
    if (parent == nullptr) continue;
    int p = o.support_predicate;
    if (p == 0) {
      if (o.label == Label::kWall) add(o.id, o.support_id, Pred("attached to"));
      continue;
    }
    const bool resting = p == Pred("standing on") || p == Pred("lying on");
    const Label pl = parent->label;
    if (resting && (pl == Label::kShelf || pl == Label::kCabinet || pl == Label::kWardrobe) &&
        o.surface_index >= 0 &&
        o.surface_index + 1 < static_cast<int>(parent->design->surfaces.size())) {
      p = Pred("standing in");  // on an inner board
    } else if (o.label == Label::kSink && pl == Label::kCounter) {
      add(o.id, o.support_id, Pred("build in"));
    } else if (o.label == Label::kBlanket) {
      add(o.id, o.support_id, Pred("cover"));
    } else if ((o.label == Label::kPillow || o.label == Label::kBlanket) && Comfortable(pl)) {
      add(o.id, o.support_id, Pred("belonging to"));
    }
    add(o.id, o.support_id, p);
    if (resting) add(o.id, o.support_id, Pred("supported by"));
  }
  // Wall pieces of one side, and walls at a corner, are attached to each other.
  for (std::size_t i = 0; i < room.objects.size(); ++i) {
    for (std::size_t j = i + 1; j < room.objects.size(); ++j) {
      const PlacedObject& a = room.objects[i];
      const PlacedObject& b = room.objects[j];
      if (a.label != Label::kWall || b.label != Label::kWall) continue;
      if (BoxGap(a.WorldBounds(), b.WorldBounds()) < 0.12F) {
        add(a.id, b.id, Pred("attached to"));
        add(b.id, a.id, Pred("attached to"));
      }
    }
  }

  // Pairwise predicates.
  const Eigen::Matrix3f view = room.viewpoint.linear();
  for (std::size_t i = 0; i < facts.size(); ++i) {
    for (std::size_t j = i + 1; j < facts.size(); ++j) {
      const ObjectFacts& a = facts[i];
      const ObjectFacts& b = facts[j];
      auto both = [&](const char* pred) {
        add(a.id, b.id, Pred(pred));
        add(b.id, a.id, Pred(pred));
      };
      const DesignTruth& ta = *a.truth;
      const DesignTruth& tb = *b.truth;
      if (!ta.color.empty() && ta.color == tb.color) both("same color");
      if (!ta.shape.empty() && ta.shape == tb.shape) both("same shape");
      if (a.label == b.label) both("same object type");
      if (!ta.texture.empty() && ta.texture == tb.texture) both("same texture");
      if (!ta.material.empty() && ta.material == tb.material) both("same material");
      if (!ta.state.empty() && ta.state == tb.state) both("same state");

      const float gap = BoxGap(a.box, b.box);
      const Eigen::Vector2f dc = (a.center - b.center).head<2>();
      const bool neighbours = dc.norm() < params.neighbour_distance;
      const bool floor_or_ceiling = a.label == Label::kFloor || a.label == Label::kCeiling ||
                                    b.label == Label::kFloor || b.label == Label::kCeiling;
      if (gap < params.close_by_gap && !floor_or_ceiling) both("close by");
      if (a.structural || b.structural) continue;
      if (neighbours) {
        // In the viewpoint's frame: x to the right, y away from the viewer.
        const Eigen::Vector3f d = view.transpose() * (a.center - b.center);
        const float m = params.lateral_margin;
        if (std::abs(d.x()) > m && std::abs(d.x()) > 0.5F * std::abs(d.y())) {
          const bool a_left = d.x() < 0.0F;
          add(a.id, b.id, Pred(a_left ? "left" : "right"));
          add(b.id, a.id, Pred(a_left ? "right" : "left"));
        }
        if (std::abs(d.y()) > m && std::abs(d.y()) > 0.5F * std::abs(d.x())) {
          const bool a_front = d.y() < 0.0F;
          add(a.id, b.id, Pred(a_front ? "front" : "behind"));
          add(b.id, a.id, Pred(a_front ? "behind" : "front"));
        }
        if (a.box.min().z() > b.box.max().z() + 0.1F) {
          add(a.id, b.id, Pred("higher than"));
          add(b.id, a.id, Pred("lower than"));
        } else if (b.box.min().z() > a.box.max().z() + 0.1F) {
          add(b.id, a.id, Pred("higher than"));
          add(a.id, b.id, Pred("lower than"));
        }
        if (a.volume > params.size_ratio * b.volume) {
          add(a.id, b.id, Pred("bigger than"));
          add(b.id, a.id, Pred("smaller than"));
        } else if (b.volume > params.size_ratio * a.volume) {
          add(b.id, a.id, Pred("bigger than"));
          add(a.id, b.id, Pred("smaller than"));
        }
        if (Comfortable(a.label) && Hard(b.label)) add(a.id, b.id, Pred("more comfortable than"));
        if (Comfortable(b.label) && Hard(a.label)) add(b.id, a.id, Pred("more comfortable than"));
      }
      if (dc.norm() < 1.5F * params.neighbour_distance &&
          std::abs(a.luminance - b.luminance) > params.luminance_gap) {
        const bool a_bright = a.luminance > b.luminance;
        add(a.id, b.id, Pred(a_bright ? "brighter than" : "darker than"));
        add(b.id, a.id, Pred(a_bright ? "darker than" : "brighter than"));
      }
    }
  }
  (void)rng;
  std::sort(out.begin(), out.end(), [](const Relationship& x, const Relationship& y) {
    return std::tie(x.subject_id, x.object_id, x.predicate) < std::tie(y.subject_id, y.object_id, y.predicate);
  });
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<Relationship> DeriveRelationships(const Room& room, const RelationshipParams& params,
                                              Rng& rng) {
  const std::vector<Relationship> candidates = CandidateRelationships(room, params, rng);
  // Group the candidates into units: an edge with its inverse or mirror is one unit.
  std::map<std::tuple<std::int32_t, std::int32_t, int>, bool> present;
  for (const auto& r : candidates) present[{r.subject_id, r.object_id, r.predicate}] = true;
  auto inverse_of = [](int p) -> int {
    const std::string_view n = kPredicates[static_cast<std::size_t>(p)];
    if (n == "left") return PredicateIndex("right").value_or(0);
    if (n == "right") return PredicateIndex("left").value_or(0);
    if (n == "front") return PredicateIndex("behind").value_or(0);
    if (n == "behind") return PredicateIndex("front").value_or(0);
    if (n == "brighter than") return PredicateIndex("darker than").value_or(0);
    if (n == "darker than") return PredicateIndex("brighter than").value_or(0);
    if (n == "higher than") return PredicateIndex("lower than").value_or(0);
    if (n == "lower than") return PredicateIndex("higher than").value_or(0);
    if (n == "bigger than") return PredicateIndex("smaller than").value_or(0);
    if (n == "smaller than") return PredicateIndex("bigger than").value_or(0);
    if (n.starts_with("same") || n == "close by" || n == "attached to") return p;
    return -1;
  };
  // Units per "lead" predicate (the first of an inverse pair, or the predicate itself).
  std::map<int, std::vector<Unit>> units;
  std::set<std::tuple<std::int32_t, std::int32_t, int>> used;
  for (const auto& r : candidates) {
    if (used.count({r.subject_id, r.object_id, r.predicate})) continue;
    Unit u;
    u.edges[0] = r;
    used.insert({r.subject_id, r.object_id, r.predicate});
    const int inv = inverse_of(r.predicate);
    if (inv >= 0 && present.count({r.object_id, r.subject_id, inv}) &&
        !used.count({r.object_id, r.subject_id, inv})) {
      u.edges[1] = {r.object_id, r.subject_id, inv};
      u.count = 2;
      used.insert({r.object_id, r.subject_id, inv});
    }
    const int lead = inv >= 0 && inv != r.predicate ? std::min(inv, r.predicate) : r.predicate;
    units[lead].push_back(u);
  }
  // Budget per lead predicate, in edges.
  const double per_object = rng.Uniform(params.min_per_object, params.max_per_object);
  const double total = per_object * static_cast<double>(room.objects.size());
  std::map<int, double> budget;
  for (const Share& s : kShares) {
    const int p = Pred(s.predicate);
    const int inv = inverse_of(p);
    const int lead = inv >= 0 && inv != p ? std::min(inv, p) : p;
    budget[lead] += s.share * total;
  }
  // First pass: what each predicate can give; then hand the shortfall to those with more.
  std::map<int, double> take;
  double shortfall = 0.0;
  double spare_weight = 0.0;
  for (const auto& [lead, b] : budget) {
    double available = 0;
    for (const Unit& u : units[lead]) available += u.count;
    take[lead] = std::min(b, available);
    shortfall += b - take[lead];
    if (available > b) spare_weight += b;
  }
  for (auto& [lead, t] : take) {
    double available = 0;
    for (const Unit& u : units[lead]) available += u.count;
    if (available > budget[lead] && spare_weight > 0) {
      t = std::min(available, t + shortfall * budget[lead] / spare_weight);
    }
  }
  std::vector<Relationship> out;
  for (auto& [lead, list] : units) {
    if (!take.count(lead)) continue;
    rng.Shuffle(list);
    const int want = rng.StochasticRound(take[lead]);
    int got = 0;
    for (const Unit& u : list) {
      if (got >= want) break;
      for (int k = 0; k < u.count; ++k) out.push_back(u.edges[static_cast<std::size_t>(k)]);
      got += u.count;
    }
  }
  std::sort(out.begin(), out.end(), [](const Relationship& x, const Relationship& y) {
    return std::tie(x.subject_id, x.object_id, x.predicate) < std::tie(y.subject_id, y.object_id, y.predicate);
  });
  return out;
}

}  // namespace sgalign::generator

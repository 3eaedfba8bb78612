#include "sgalign/generator/rescans.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <set>

namespace sgalign::generator {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

bool Movable(const PlacedObject& o) {
  return o.design->movable && !IsStructural(o.label) && o.label != Label::kDoor &&
         o.label != Label::kWindow;
}

// Ids of every object resting (transitively) on `root`, root included.
std::vector<std::int32_t> WithDependents(const Room& room, std::int32_t root) {
  std::vector<std::int32_t> out = {root};
  for (std::size_t k = 0; k < out.size(); ++k) {
    for (const PlacedObject& o : room.objects) {
      if (o.support_id == out[k] && o.surface_index >= 0 &&
          std::find(out.begin(), out.end(), o.id) == out.end()) {
        out.push_back(o.id);
      }
    }
  }
  return out;
}

Eigen::Isometry3f YawMove(const Eigen::Vector3f& pivot, float yaw, const Eigen::Vector3f& shift) {
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.translate(pivot + shift);
  t.rotate(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()));
  t.translate(-pivot);
  return t;
}

}  // namespace

Rescan MakeRescan(const Room& reference, const RescanParams& params, Rng& rng) {
  Rescan out;
  out.room = reference;
  Room& room = out.room;
  std::set<std::int32_t> touched;

  // Removed: small or movable things, with whatever rests on them.
  std::vector<std::int32_t> removable;
  for (const PlacedObject& o : room.objects) {
    if (Movable(o)) removable.push_back(o.id);
  }
  const int n_remove = rng.StochasticRound(params.remove_fraction * static_cast<double>(removable.size()));
  rng.Shuffle(removable);
  for (int k = 0; k < n_remove && k < static_cast<int>(removable.size()); ++k) {
    for (std::int32_t id : WithDependents(room, removable[static_cast<std::size_t>(k)])) {
      if (touched.insert(id).second) out.changes.removed.push_back(id);
    }
  }
  std::erase_if(room.objects, [&](const PlacedObject& o) {
    return std::find(out.changes.removed.begin(), out.changes.removed.end(), o.id) != out.changes.removed.end();
  });

  // Moved: shift and turn on the same support; dependents follow.
  std::vector<std::int32_t> movable;
  for (const PlacedObject& o : room.objects) {
    if (Movable(o) && !touched.count(o.id)) movable.push_back(o.id);
  }
  rng.Shuffle(movable);
  const int n_move = rng.StochasticRound(params.move_fraction * static_cast<double>(movable.size()));
  for (int k = 0; k < n_move && k < static_cast<int>(movable.size()); ++k) {
    const std::int32_t id = movable[static_cast<std::size_t>(k)];
    if (touched.count(id)) continue;
    const std::vector<std::int32_t> group = WithDependents(room, id);
    std::vector<std::int32_t> ignore = group;
    const PlacedObject* base = room.Find(id);
    if (base->support_id != 0) ignore.push_back(base->support_id);
    for (int attempt = 0; attempt < 8; ++attempt) {
      const float dist = rng.UniformF(0.1F, params.max_move);
      const float dir = rng.UniformF(0.0F, 2.0F * kPi);
      // Things on furniture move less than things on the floor.
      const float scale = base->surface_index >= 0 ? 0.3F : 1.0F;
      const Eigen::Vector3f shift(scale * dist * std::cos(dir), scale * dist * std::sin(dir), 0.0F);
      const float yaw = rng.UniformF(-0.8F, 0.8F);
      const Eigen::Isometry3f move = YawMove(base->pose.translation(), yaw, shift);
      bool ok = true;
      for (std::int32_t gid : group) {
        PlacedObject cand = *room.Find(gid);
        cand.pose = move * cand.pose;
        std::vector<std::int32_t> ig = ignore;
        if (!FitsInRoom(room, cand, ig)) {
          ok = false;
          break;
        }
      }
      if (!ok) continue;
      for (std::int32_t gid : group) {
        for (PlacedObject& o : room.objects) {
          if (o.id != gid) continue;
          o.pose = move * o.pose;
          MovedObject m;
          m.id = gid;
          m.transform = move.matrix();
          out.changes.moved.push_back(m);
          touched.insert(gid);
        }
      }
      break;
    }
  }

  // Relabelled: the annotation of an object changes to a similar class.
  const int n_relabel = rng.StochasticRound(params.relabel_fraction * static_cast<double>(room.objects.size()));
  for (int k = 0; k < n_relabel; ++k) {
    PlacedObject& o = room.objects[rng.Index(room.objects.size())];
    if (IsStructural(o.label) || touched.count(o.id)) continue;
    const auto similar = SimilarLabels(o.label);
    const Label to = similar[rng.Index(similar.size())];
    out.changes.relabelled.push_back({o.id, std::string(Info(o.label).name), std::string(Info(to).name)});
    o.label = to;
    touched.insert(o.id);
  }

  // Added: new small things on furniture or the floor, with new ids.
  const int n_add = rng.UniformInt(0, static_cast<int>(params.max_added));
  std::int32_t next_id = std::max(reference.MaxId(), room.MaxId()) + 1;
  for (int k = 0; k < n_add; ++k) {
    static constexpr std::array<Label, 6> kNew = {Label::kObject, Label::kBox, Label::kBag,
                                                  Label::kClothes, Label::kBottle, Label::kPlant};
    DesignRequest req;
    req.label = kNew[rng.Index(kNew.size())];
    req.room = room.type;
    req.variant = 0;
    auto design = std::make_shared<const ObjectDesign>(BuildDesign(req, rng));
    // On a random hard support surface, else on the floor.
    std::vector<std::pair<std::size_t, int>> surfaces;
    for (std::size_t i = 0; i < room.objects.size(); ++i) {
      const PlacedObject& o = room.objects[i];
      for (std::size_t s = 0; s < o.design->surfaces.size(); ++s) {
        if (o.label != Label::kWindow && o.pose.translation().z() + o.design->surfaces[s].height < 1.9F) {
          surfaces.push_back({i, static_cast<int>(s)});
        }
      }
    }
    for (int attempt = 0; attempt < 10; ++attempt) {
      PlacedObject o;
      o.id = next_id;
      o.design = design;
      o.label = design->label;
      if (!surfaces.empty() && rng.Bernoulli(0.6)) {
        const auto [index, s] = surfaces[rng.Index(surfaces.size())];
        const PlacedObject& support = room.objects[index];
        if (design->bounds.sizes().z() > support.design->surfaces[static_cast<std::size_t>(s)].clearance) continue;
        o.pose = PoseOnSurface(support, s, *design, rng.UniformF(-1, 1), rng.UniformF(-1, 1), rng.UniformF(0, 2 * kPi));
        o.support_id = support.id;
        o.surface_index = s;
        o.support_predicate = RestingPredicate(*design, *support.design, rng);
        if (!FitsInRoom(room, o, {support.id})) continue;
      } else {
        Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
        pose.translate(Eigen::Vector3f(rng.UniformF(0.3F, room.width - 0.3F), rng.UniformF(0.3F, room.depth - 0.3F), 0.0F));
        pose.rotate(Eigen::AngleAxisf(rng.UniformF(0, 2 * kPi), Eigen::Vector3f::UnitZ()));
        o.pose = pose;
        for (const PlacedObject& f : room.objects) {
          if (f.label == Label::kFloor) o.support_id = f.id;
        }
        o.support_predicate = RestingPredicate(*design, *design, rng);
        if (!FitsInRoom(room, o, {})) continue;
      }
      room.objects.push_back(o);
      out.changes.added.push_back(next_id);
      ++next_id;
      break;
    }
  }
  std::sort(out.changes.removed.begin(), out.changes.removed.end());
  std::sort(out.changes.moved.begin(), out.changes.moved.end(),
            [](const MovedObject& a, const MovedObject& b) { return a.id < b.id; });
  std::sort(out.changes.relabelled.begin(), out.changes.relabelled.end(),
            [](const RelabelledObject& a, const RelabelledObject& b) { return a.id < b.id; });
  return out;
}

Eigen::Isometry3f RandomScanFrame(Rng& rng) {
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.translate(Eigen::Vector3f(rng.UniformF(-3.0F, 3.0F), rng.UniformF(-3.0F, 3.0F), rng.UniformF(-0.2F, 0.2F)));
  t.rotate(Eigen::AngleAxisf(rng.UniformF(0.0F, 2.0F * kPi), Eigen::Vector3f::UnitZ()));
  return t;
}

}  // namespace sgalign::generator

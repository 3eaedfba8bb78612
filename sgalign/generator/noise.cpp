#include "sgalign/generator/noise.h"

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <tuple>

#include <Eigen/Geometry>

#include "sgalign/core/predicates.h"
#include "sgalign/generator/catalogue.h"
#include "sgalign/generator/object_designs.h"

namespace sgalign::generator {
namespace {

int DrawPercent(const NoiseParams& params, Rng& rng) {
  return rng.UniformInt(params.min_percent, params.max_percent);
}

std::size_t CountFor(int percent, std::size_t n) {
  return static_cast<std::size_t>(static_cast<double>(percent) / 100.0 * static_cast<double>(n));
}

void SetLabel(SceneObject& o, Label label) {
  const LabelInfo& info = Info(label);
  o.label = std::string(info.name);
  o.global_id = info.global_id;
  o.nyu40 = info.nyu40;
  o.eigen13 = info.eigen13;
  o.rio27 = info.rio27;
}

void RemoveRelationships(std::vector<Relationship>& rels, const NoiseParams& params, Rng& rng) {
  const std::size_t n = CountFor(DrawPercent(params, rng), rels.size());
  const std::vector<std::size_t> drop = SampleWithoutReplacement(rng, rels.size(), n);
  std::vector<Relationship> kept;
  kept.reserve(rels.size() - drop.size());
  std::size_t d = 0;
  for (std::size_t i = 0; i < rels.size(); ++i) {
    if (d < drop.size() && drop[d] == i) {
      ++d;
      continue;
    }
    kept.push_back(rels[i]);
  }
  rels.swap(kept);
}

void RemoveObjects(SceneGraph& g, const NoiseParams& params, Rng& rng) {
  const std::size_t n = CountFor(DrawPercent(params, rng), g.objects.size());
  const std::vector<std::size_t> drop = SampleWithoutReplacement(rng, g.objects.size(), n);
  std::set<std::int32_t> removed;
  for (std::size_t i : drop) removed.insert(g.objects[i].id);
  std::erase_if(g.objects, [&](const SceneObject& o) { return removed.count(o.id) > 0; });
  std::erase_if(g.relationships, [&](const Relationship& r) {
    return removed.count(r.subject_id) > 0 || removed.count(r.object_id) > 0;
  });
}

// The attribute words an annotator gives a freshly drawn object of `label`, in typical sizes.
AttributeMap FreshObjectWords(Label label, Rng& rng) {
  switch (label) {
    case Label::kWall:
      return BuildWall(rng.UniformF(1.0F, 4.0F), 2.6F, "white", rng).attributes;
    case Label::kFloor:
      return BuildFloor(rng.UniformF(3.0F, 6.0F), rng.UniformF(3.0F, 6.0F), rng).attributes;
    case Label::kCeiling:
      return BuildCeiling(rng.UniformF(3.0F, 6.0F), rng.UniformF(3.0F, 6.0F), rng).attributes;
    case Label::kDoor:
      return BuildDoor(rng.UniformF(1.0F, 3.0F), rng).attributes;
    case Label::kWindow:
      return BuildWindow(rng.UniformF(1.0F, 3.0F), 2.6F, rng).attributes;
    default:
      break;
  }
  DesignRequest request;
  request.label = label;
  return BuildDesign(request, rng).attributes;
}

void WrongLabels(SceneGraph& g, const NoiseParams& params, Rng& rng) {
  const std::size_t n = CountFor(DrawPercent(params, rng), g.objects.size());
  for (std::size_t i : SampleWithoutReplacement(rng, g.objects.size(), n)) {
    SceneObject& o = g.objects[i];
    const auto current = LabelFromName(o.label);
    Label to = static_cast<Label>(rng.Index(static_cast<std::size_t>(kNumLabels)));
    while (current && to == *current) to = static_cast<Label>(rng.Index(static_cast<std::size_t>(kNumLabels)));
    SetLabel(o, to);
    if (params.wrong_label_attributes) o.attributes = FreshObjectWords(to, rng);
  }
}

void WrongPredicates(std::vector<Relationship>& rels, const NoiseParams& params, Rng& rng) {
  const std::size_t n = CountFor(DrawPercent(params, rng), rels.size());
  const int inside = PredicateIndex("inside").value_or(-1);
  for (std::size_t i : SampleWithoutReplacement(rng, rels.size(), n)) {
    int p = rels[i].predicate;
    while (p == rels[i].predicate || p == 0 || p == inside) {
      p = static_cast<int>(rng.Index(static_cast<std::size_t>(kNumPredicates)));
    }
    rels[i].predicate = p;
  }
  // A changed predicate may now duplicate another edge of the same pair: keep one.
  std::set<std::tuple<std::int32_t, std::int32_t, int>> seen;
  std::erase_if(rels, [&](const Relationship& r) {
    return !seen.insert({r.subject_id, r.object_id, r.predicate}).second;
  });
}

}  // namespace

std::string_view NoiseScenarioName(NoiseScenario scenario) {
  switch (scenario) {
    case NoiseScenario::kRelationshipsRemoved: return "rel_removed";
    case NoiseScenario::kObjectsRemoved: return "obj_removed";
    case NoiseScenario::kRelationshipsAndObjectsRemoved: return "rel_obj_removed";
    case NoiseScenario::kWrongLabels: return "wrong_labels";
    case NoiseScenario::kWrongLabelsAndRelationships: return "wrong_labels_rels";
  }
  return "unknown";
}

SceneGraph ApplySemanticNoise(const SceneGraph& graph, NoiseScenario scenario,
                              const NoiseParams& params, Rng& rng) {
  SceneGraph g;
  g.scene_id = graph.scene_id;
  g.objects = graph.objects;
  g.relationships = graph.relationships;
  switch (scenario) {
    case NoiseScenario::kRelationshipsRemoved:
      RemoveRelationships(g.relationships, params, rng);
      break;
    case NoiseScenario::kObjectsRemoved:
      RemoveObjects(g, params, rng);
      break;
    case NoiseScenario::kRelationshipsAndObjectsRemoved:
      RemoveObjects(g, params, rng);
      RemoveRelationships(g.relationships, params, rng);
      break;
    case NoiseScenario::kWrongLabels:
      WrongLabels(g, params, rng);
      break;
    case NoiseScenario::kWrongLabelsAndRelationships:
      WrongLabels(g, params, rng);
      WrongPredicates(g.relationships, params, rng);
      break;
  }
  return g;
}

PredictedSegmentation PredictSegmentation(
    const SceneGraph& scan, const std::unordered_map<std::int32_t, std::int32_t>& supports,
    std::int32_t first_new_id, const PredictionParams& params, Rng& rng) {
  PredictedSegmentation seg;
  const ScanCloud& cloud = *scan.scan_cloud;
  seg.point_instance = cloud.object_ids;
  for (const SceneObject& o : scan.objects) seg.origin[o.id] = o.id;
  std::int32_t next = first_new_id;
  // Under-segmentation: small things merged into their support.
  std::unordered_map<std::int32_t, std::int32_t> merged_into;
  for (const SceneObject& o : scan.objects) {
    auto it = supports.find(o.id);
    if (it == supports.end() || o.points.size() > 600) continue;
    const SceneObject* parent = scan.FindObject(it->second);
    if (parent == nullptr || parent->label == "floor" || parent->label == "wall" ||
        parent->label == "ceiling") {
      continue;
    }
    if (rng.Bernoulli(params.merge_probability)) merged_into[o.id] = it->second;
  }
  // Over-segmentation: a cut through the object's points along its longest horizontal axis.
  struct Split {
    int axis;
    float at;
    std::int32_t new_id;
  };
  std::unordered_map<std::int32_t, Split> splits;
  for (const SceneObject& o : scan.objects) {
    if (static_cast<int>(o.points.size()) < params.split_min_points || merged_into.count(o.id)) continue;
    if (!rng.Bernoulli(params.split_probability)) continue;
    Eigen::AlignedBox3f box;
    for (const auto& p : o.points.xyz) box.extend(p);
    const int axis = box.sizes().x() >= box.sizes().y() ? 0 : 1;
    const float at = box.min()[axis] + box.sizes()[axis] * rng.UniformF(0.3F, 0.7F);
    splits[o.id] = {axis, at, next};
    seg.origin[next] = o.id;
    ++next;
  }
  for (std::size_t i = 0; i < seg.point_instance.size(); ++i) {
    std::int32_t& id = seg.point_instance[i];
    auto m = merged_into.find(id);
    if (m != merged_into.end()) {
      id = m->second;
      continue;
    }
    auto s = splits.find(id);
    if (s != splits.end() && cloud.points.xyz[i][s->second.axis] > s->second.at) id = s->second.new_id;
  }
  for (const auto& [child, parent] : merged_into) seg.origin.erase(child);
  return seg;
}

SceneGraph PredictSubsceneGraph(const SceneGraph& subscene,
                                const std::vector<std::uint32_t>& point_indices,
                                const PredictedSegmentation& segmentation,
                                const PredictionParams& params, int min_listed_points,
                                int min_relationship_points, Rng& rng) {
  SceneGraph out;
  out.scene_id = subscene.scene_id;
  const ScanCloud& cloud = *subscene.scan_cloud;
  ScanCloud predicted = cloud;
  std::map<std::int32_t, PointCloud> per_instance;
  for (std::size_t k = 0; k < point_indices.size() && k < cloud.points.size(); ++k) {
    const std::int32_t id = segmentation.point_instance[point_indices[k]];
    predicted.object_ids[k] = id;
    if (!segmentation.origin.count(id)) continue;
    PointCloud& pc = per_instance[id];
    pc.xyz.push_back(cloud.points.xyz[k]);
    if (cloud.points.has_color()) pc.rgb.push_back(cloud.points.rgb[k]);
  }
  std::unordered_map<std::int32_t, std::size_t> counts;
  for (auto& [id, points] : per_instance) {
    if (static_cast<int>(points.size()) < min_listed_points) continue;
    const SceneObject* origin = subscene.FindObject(segmentation.origin.at(id));
    if (origin == nullptr) continue;
    SceneObject o = *origin;
    o.id = id;
    o.points = std::move(points);
    if (rng.Bernoulli(params.label_confusion)) {
      if (const auto label = LabelFromName(o.label)) {
        const auto similar = SimilarLabels(*label);
        SetLabel(o, similar[rng.Index(similar.size())]);
      }
    }
    for (auto it = o.attributes.begin(); it != o.attributes.end();) {
      std::erase_if(it->second, [&](const std::string&) { return rng.Bernoulli(params.attribute_drop); });
      it = it->second.empty() ? o.attributes.erase(it) : std::next(it);
    }
    if (rng.Bernoulli(params.attribute_wrong_color)) {
      const auto colors = ColorWords();
      o.attributes["color"] = {std::string(colors[rng.Index(colors.size())].word)};
    }
    counts[o.id] = o.points.size();
    out.objects.push_back(std::move(o));
  }
  std::sort(out.objects.begin(), out.objects.end(),
            [](const SceneObject& a, const SceneObject& b) { return a.id < b.id; });
  // Relationships through the segmentation: an edge of a ground-truth object goes to the
  // predicted instance that keeps its id (the larger part of a split, the support of a merge).
  std::unordered_map<std::int32_t, std::int32_t> to_predicted;
  for (const auto& [pid, gid] : segmentation.origin) {
    if (pid == gid) to_predicted[gid] = pid;
  }
  auto present = [&](std::int32_t id) {
    auto it = counts.find(id);
    return it != counts.end() && static_cast<int>(it->second) >= min_relationship_points;
  };
  std::set<std::tuple<std::int32_t, std::int32_t, int>> edges;
  for (const Relationship& r : subscene.relationships) {
    auto s = to_predicted.find(r.subject_id);
    auto o = to_predicted.find(r.object_id);
    if (s == to_predicted.end() || o == to_predicted.end() || s->second == o->second) continue;
    if (!present(s->second) || !present(o->second)) continue;
    if (rng.Bernoulli(params.missed_relationships)) continue;
    edges.insert({s->second, o->second, r.predicate});
  }
  std::vector<std::int32_t> ids;
  for (const auto& o : out.objects) {
    if (present(o.id)) ids.push_back(o.id);
  }
  const int spurious = rng.StochasticRound(params.spurious_relationships * static_cast<double>(edges.size()));
  static const std::array<std::string_view, 8> kGuesses = {"close by", "left", "right", "front", "behind",
                                                           "same color", "standing on", "attached to"};
  for (int k = 0; k < spurious && ids.size() >= 2; ++k) {
    const std::int32_t a = ids[rng.Index(ids.size())];
    const std::int32_t b = ids[rng.Index(ids.size())];
    if (a == b) continue;
    edges.insert({a, b, PredicateIndex(kGuesses[rng.Index(kGuesses.size())]).value_or(6)});
  }
  for (const auto& [s, o, p] : edges) out.relationships.push_back({s, o, p});
  out.scan_cloud = std::move(predicted);
  return out;
}

}  // namespace sgalign::generator

#include "sgalign/dataset/realism_stats.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <unordered_map>

#include <fmt/format.h>

#include "sgalign/core/point_kdtree.h"

namespace sgalign {
namespace {

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double f = pos - static_cast<double>(lo);
  return values[lo] * (1.0 - f) + values[hi] * f;
}

double Share(std::size_t part, std::size_t whole) {
  return whole == 0 ? 0.0 : static_cast<double>(part) / static_cast<double>(whole);
}

std::string BagKey(const SceneObject& o) {
  std::vector<std::string> words;
  for (const auto& [kind, list] : o.attributes) {
    for (const std::string& w : list) words.push_back(kind + ":" + w);
  }
  std::sort(words.begin(), words.end());
  std::string key;
  for (const std::string& w : words) key += w + ";";
  return key;
}

RealismRow Row(std::string key, std::string name, double value, std::string real, double lo,
               double hi) {
  RealismRow r;
  r.key = std::move(key);
  r.name = std::move(name);
  r.value = value;
  r.real = std::move(real);
  r.lo = lo;
  r.hi = hi;
  r.inside = value >= lo && value <= hi;
  return r;
}

// A real share with a relative tolerance (+-15 % for the relationship rows).
RealismRow Relative(std::string key, std::string name, double value, double real,
                    double tolerance) {
  return Row(std::move(key), std::move(name), value, fmt::format("{:.3f}", real),
             real * (1.0 - tolerance), real * (1.0 + tolerance));
}

}  // namespace

void MeasurePairPoints(const std::vector<Eigen::Vector3f>& a,
                       const std::vector<std::int32_t>& a_ids,
                       const std::vector<Eigen::Vector3f>& b,
                       const std::unordered_set<std::int32_t>& shared_ids, PairPointCounts& out) {
  out.points += a.size();
  if (b.empty()) return;
  const PointKdTree tree(b);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto nearest = tree.Nearest(a[i]);
    if (!nearest) continue;
    if (b[nearest->index] == a[i]) ++out.exact_twins;
    const float d = std::sqrt(nearest->squared_distance);
    if (d < 0.01F) ++out.within_1cm;
    if (i < a_ids.size() && shared_ids.count(a_ids[i]) != 0)
      out.shared_object_distances.push_back(d);
  }
}

std::unordered_set<std::int32_t> SharedObjectIds(const SceneGraph& a, const SceneGraph& b) {
  std::unordered_set<std::int32_t> in_b;
  for (const SceneObject& o : b.objects) {
    if (!o.points.empty()) in_b.insert(o.id);
  }
  std::unordered_set<std::int32_t> shared;
  for (const SceneObject& o : a.objects) {
    if (!o.points.empty() && in_b.count(o.id) != 0) shared.insert(o.id);
  }
  return shared;
}

std::vector<double> SharedObjectCountRatios(const SceneGraph& a, const SceneGraph& b) {
  std::unordered_map<std::int32_t, std::size_t> b_counts;
  for (const SceneObject& o : b.objects) {
    if (!o.points.empty()) b_counts[o.id] = o.points.size();
  }
  std::vector<double> ratios;
  for (const SceneObject& o : a.objects) {
    auto it = b_counts.find(o.id);
    if (o.points.empty() || it == b_counts.end()) continue;
    const std::size_t a_count = o.points.size();
    const std::size_t b_count = it->second;
    ratios.push_back(static_cast<double>(std::min(a_count, b_count)) /
                     static_cast<double>(std::max(a_count, b_count)));
  }
  return ratios;
}

std::size_t RepeatedPoints(const std::vector<Eigen::Vector3f>& points) {
  std::vector<std::array<float, 3>> sorted;
  sorted.reserve(points.size());
  for (const Eigen::Vector3f& p : points) sorted.push_back({p.x(), p.y(), p.z()});
  std::sort(sorted.begin(), sorted.end());
  const auto distinct =
      static_cast<std::size_t>(std::unique(sorted.begin(), sorted.end()) - sorted.begin());
  return points.size() - distinct;
}

void MeasureAttributeBags(const SceneGraph& scan, BagCounts& out) {
  std::map<std::string, int> bags;
  std::map<std::string, int> label_bags;
  for (const SceneObject& o : scan.objects) {
    const std::string key = BagKey(o);
    ++bags[key];
    ++label_bags[o.label + "|" + key];
  }
  for (const SceneObject& o : scan.objects) {
    const std::string key = BagKey(o);
    ++out.objects;
    if (key.empty()) ++out.empty_bag;
    if (bags[key] == 1) ++out.unique_bag;
    if (label_bags[o.label + "|" + key] == 1) ++out.unique_label_bag;
  }
}

std::vector<RealismRow> RealismRows(const RealismInputs& in) {
  std::vector<RealismRow> rows;
  const PairPointCounts& p = in.pairs;
  std::vector<double> distances(p.shared_object_distances.begin(), p.shared_object_distances.end());
  rows.push_back(Row("exact_twin_share", "points of A with an exact twin in an overlapping B",
                     Share(p.exact_twins, p.points), "0.000", 0.0, 0.01));
  rows.push_back(Row("within_1cm_share", "points of A within 1 cm of a point of B",
                     Share(p.within_1cm, p.points), "0.042", 0.02, 0.10));
  rows.push_back(
      Row("shared_object_nn_median_cm",
          "median distance from a shared object's point in A to the nearest point of B (cm)",
          100.0 * Quantile(distances, 0.5), "3.8", 2.0, 6.0));
  rows.push_back(Row("count_ratio_median", "per shared object, min/max of its point counts: median",
                     Quantile(in.count_ratios, 0.5), "0.34", 0.26, 0.42));
  rows.push_back(Row("count_ratio_p25",
                     "per shared object, min/max of its point counts: 25th percentile",
                     Quantile(in.count_ratios, 0.25), "0.07", 0.02, 0.12));
  rows.push_back(Row("repeat_share", "points that repeat exactly within one sub-scene",
                     Share(in.repeated_points, in.subscene_points), "0.56-0.59", 0.45, 0.65));
  rows.push_back(Row("unannotated_share", "points belonging to no object (objectId 0)",
                     Share(in.unannotated_points, in.subscene_points), "0.04-0.09", 0.03, 0.10));
  RealismRow ppo =
      Row("points_per_object_median", "points per object in a sub-scene: median",
          Quantile(in.points_per_object, 0.5), "246-895 (p10 54, p90 1458-2626)", 200.0, 900.0);
  ppo.detail = fmt::format("p10 {:.0f}, p90 {:.0f}", Quantile(in.points_per_object, 0.1),
                           Quantile(in.points_per_object, 0.9));
  rows.push_back(ppo);
  const BagCounts& b = in.bags;
  rows.push_back(Row("unique_bag_share",
                     "objects whose attribute-word bag is unique within their scan",
                     Share(b.unique_bag, b.objects), "0.588", 0.528, 0.648));
  rows.push_back(Row("empty_bag_share", "objects with no attribute words",
                     Share(b.empty_bag, b.objects), "0.176", 0.126, 0.226));
  rows.push_back(Row("unique_label_bag_share", "objects unique by (label, bag)",
                     Share(b.unique_label_bag, b.objects), "0.763", 0.703, 0.823));
  rows.push_back(Relative("relationships_per_object", "relationships per object",
                          in.relationships_per_object, 11.2, 0.15));
  rows.push_back(
      Relative("same_color_share", "predicate share: same color", in.same_color, 0.235, 0.15));
  rows.push_back(
      Relative("same_shape_share", "predicate share: same shape", in.same_shape, 0.171, 0.15));
  rows.push_back(Relative("same_object_type_share", "predicate share: same object type",
                          in.same_object_type, 0.109, 0.15));
  return rows;
}

}  // namespace sgalign

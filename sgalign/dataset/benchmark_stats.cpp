#include "sgalign/dataset/benchmark_stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include <Eigen/Geometry>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sgalign/core/predicates.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/io/file_io.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr std::array<const char*, 3> kSplits = {"train", "val", "test"};

// Real 3RScan/3DSSG figures (benchmark.md, "Real 3RScan/3DSSG statistics to match").
struct RealShare {
  const char* name;
  double percent;
};
constexpr std::array<RealShare, 19> kRealLabels = {{
    {"wall", 15.0}, {"chair", 8.6}, {"box", 5.4}, {"cabinet", 5.1}, {"pillow", 4.8},
    {"table", 4.5}, {"shelf", 4.1}, {"floor", 3.6}, {"window", 3.4}, {"door", 3.3},
    {"lamp", 3.2}, {"ceiling", 3.2}, {"plant", 2.9}, {"curtain", 2.1}, {"sofa", 1.1},
    {"clothes", 1.1}, {"towel", 1.0}, {"sink", 1.0}, {"object", 20.0}}};
constexpr std::array<RealShare, 15> kRealPredicates = {{
    {"same color", 23.5}, {"same shape", 17.0}, {"same object type", 11.0},
    {"same texture", 5.4}, {"left", 5.4}, {"right", 5.4}, {"same material", 5.2},
    {"close by", 4.9}, {"attached to", 4.3}, {"brighter than", 3.7}, {"darker than", 3.7},
    {"front", 2.4}, {"behind", 2.4}, {"standing on", 2.3}, {"lying on", 0.8}}};

double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double f = pos - static_cast<double>(lo);
  return sorted[lo] * (1.0 - f) + sorted[hi] * f;
}

std::string Dist(const Distribution& d, int precision = 0) {
  return fmt::format("median {:.{}f}, p10 {:.{}f}, p90 {:.{}f} (min {:.{}f}, max {:.{}f}, mean {:.{}f})", d.median,
                     precision, d.p10, precision, d.p90, precision, d.min, precision, d.max, precision,
                     d.mean, precision);
}

Json DistJson(const Distribution& d) {
  return Json{{"count", d.count}, {"mean", d.mean}, {"min", d.min}, {"p10", d.p10},
              {"median", d.median}, {"p90", d.p90}, {"max", d.max}};
}

void Normalize(std::map<std::string, double>& counts) {
  double total = 0;
  for (const auto& [k, v] : counts) total += v;
  if (total <= 0) return;
  for (auto& [k, v] : counts) v /= total;
}

std::string AttributeKey(const SceneObject& o) {
  std::string key = o.label + "|";
  for (const auto& [kind, words] : o.attributes) {
    key += kind + ":";
    for (const auto& w : words) key += w + ",";
    key += ";";
  }
  return key;
}

}  // namespace

Distribution Summarize(std::vector<double> values) {
  Distribution d;
  d.count = values.size();
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  d.min = values.front();
  d.max = values.back();
  d.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  d.p10 = Quantile(values, 0.1);
  d.median = Quantile(values, 0.5);
  d.p90 = Quantile(values, 0.9);
  return d;
}

StatusOr<BenchmarkStats> ComputeBenchmarkStats(const fs::path& root) {
  BenchmarkStats stats;
  {
    auto text = ReadFileBytes(root / "manifest.json");
    if (text.ok()) {
      const Json m = Json::parse(*text, nullptr, false);
      if (m.is_object()) {
        if (m.contains("preset") && m["preset"].is_string()) stats.preset = m["preset"].get<std::string>();
        if (m.contains("seed")) stats.seed = m["seed"].dump();
      }
    }
  }
  BenchmarkLoadOptions options;
  options.keep_scan_cloud = false;
  BenchmarkLoadOptions with_clouds;
  with_clouds.keep_scan_cloud = true;
  RealismInputs realism;
  std::vector<double> objects_per_scan, points_per_scan, rels_per_scan;
  std::map<std::string, double> predicates, labels, kinds;
  double objects = 0, relationships = 0, words = 0, lookalikes = 0;
  std::vector<double> sub_objects, sub_present, sub_points, obj_points, sub_median, sub_min, sub_max, sub_extent;
  double sub_rel = 0, sub_obj = 0;
  std::vector<double> anchors;
  stats.overlap_histogram.assign(10, 0);
  for (const char* split : kSplits) {
    SplitStats& ss = stats.splits[split];
    {
      SGALIGN_ASSIGN_OR_RETURN(std::vector<SceneGraph> scans, LoadBenchmarkScans(root, split, options));
      ss.scans = scans.size();
      for (const SceneGraph& g : scans) {
        objects_per_scan.push_back(static_cast<double>(g.objects.size()));
        points_per_scan.push_back(static_cast<double>(g.TotalObjectPoints()));
        rels_per_scan.push_back(static_cast<double>(g.relationships.size()));
        objects += static_cast<double>(g.objects.size());
        relationships += static_cast<double>(g.relationships.size());
        for (const Relationship& r : g.relationships) predicates[std::string(kPredicates[static_cast<std::size_t>(r.predicate)])] += 1;
        std::map<std::string, int> keys;
        for (const SceneObject& o : g.objects) {
          labels[o.label] += 1;
          for (const auto& [kind, list] : o.attributes) {
            kinds[kind] += static_cast<double>(list.size());
            words += static_cast<double>(list.size());
          }
          ++keys[AttributeKey(o)];
        }
        MeasureAttributeBags(g, realism.bags);
        for (const SceneObject& o : g.objects) {
          if (keys[AttributeKey(o)] > 1 && o.label != "wall") lookalikes += 1;
        }
      }
    }
    SGALIGN_ASSIGN_OR_RETURN(BenchmarkSplit data, LoadBenchmarkSplit(root, split, GraphSet::kGroundTruth, with_clouds));
    ss.subscenes = data.subscenes.size();
    ss.pairs = data.pairs.size();
    ss.non_overlapping_pairs = data.non_overlapping_pairs.size();
    for (const SceneGraph& g : data.subscenes) {
      sub_objects.push_back(static_cast<double>(g.objects.size()));
      double present = 0;
      std::vector<double> per;
      Eigen::AlignedBox3f box;
      for (const SceneObject& o : g.objects) {
        per.push_back(static_cast<double>(o.points.size()));
        obj_points.push_back(static_cast<double>(o.points.size()));
        if (o.points.size() >= 50) present += 1;
        for (const auto& p : o.points.xyz) box.extend(p);
      }
      sub_present.push_back(present);
      sub_points.push_back(static_cast<double>(g.TotalObjectPoints()));
      const Distribution d = Summarize(per);
      sub_median.push_back(d.median);
      sub_min.push_back(d.min);
      sub_max.push_back(d.max);
      if (!box.isEmpty()) sub_extent.push_back(std::max(box.sizes().x(), box.sizes().y()));
      sub_rel += static_cast<double>(g.relationships.size());
      sub_obj += static_cast<double>(g.objects.size());
      if (g.scan_cloud) {
        realism.subscene_points += g.scan_cloud->points.size();
        realism.repeated_points += RepeatedPoints(g.scan_cloud->points.xyz);
        realism.unannotated_points += static_cast<std::size_t>(
            std::count(g.scan_cloud->object_ids.begin(), g.scan_cloud->object_ids.end(), 0));
      }
    }
    const std::size_t measured = std::min(kRealismPairsPerSplit, data.pairs.size());
    for (std::size_t k = 0; k < measured; ++k) {
      const SubscenePair& p = data.pairs[k * data.pairs.size() / measured];
      const SceneGraph& a = data.subscenes[data.index.at(p.src_id)];
      const SceneGraph& b = data.subscenes[data.index.at(p.ref_id)];
      const std::vector<double> ratios = SharedObjectCountRatios(a, b);
      realism.count_ratios.insert(realism.count_ratios.end(), ratios.begin(), ratios.end());
      if (a.scan_cloud && b.scan_cloud) {
        MeasurePairPoints(a.scan_cloud->points.xyz, a.scan_cloud->object_ids, b.scan_cloud->points.xyz,
                          SharedObjectIds(a, b), realism.pairs);
      }
    }
    for (const SubscenePair& p : data.pairs) {
      const auto bin = std::min<std::size_t>(9, static_cast<std::size_t>(p.overlap * 10.0));
      ++stats.overlap_histogram[bin];
      anchors.push_back(static_cast<double>(p.anchor_ids.size()));
    }
  }
  stats.objects_per_scan = Summarize(objects_per_scan);
  stats.points_per_scan = Summarize(points_per_scan);
  stats.relationships_per_scan = Summarize(rels_per_scan);
  stats.relationships_per_object = objects > 0 ? relationships / objects : 0;
  stats.attribute_words_per_object = objects > 0 ? words / objects : 0;
  stats.lookalike_fraction = objects > 0 ? lookalikes / objects : 0;
  Normalize(predicates);
  Normalize(labels);
  Normalize(kinds);
  stats.predicate_shares = predicates;
  stats.label_shares = labels;
  stats.attribute_kind_shares = kinds;
  stats.objects_per_subscene = Summarize(sub_objects);
  stats.present_objects_per_subscene = Summarize(sub_present);
  stats.points_per_subscene = Summarize(sub_points);
  stats.points_per_object = Summarize(obj_points);
  stats.subscene_median_points = Summarize(sub_median);
  stats.subscene_min_points = Summarize(sub_min);
  stats.subscene_max_points = Summarize(sub_max);
  stats.subscene_extent = Summarize(sub_extent);
  stats.subscene_relationships_per_object = sub_obj > 0 ? sub_rel / sub_obj : 0;
  stats.anchors_per_pair = Summarize(anchors);
  realism.points_per_object = obj_points;
  realism.relationships_per_object = stats.relationships_per_object;
  auto share = [&predicates](const char* name) {
    auto it = predicates.find(name);
    return it == predicates.end() ? 0.0 : it->second;
  };
  realism.same_color = share("same color");
  realism.same_shape = share("same shape");
  realism.same_object_type = share("same object type");
  stats.realism = RealismRows(realism);
  return stats;
}

bool BenchmarkStats::RealismInside() const {
  return !realism.empty() &&
         std::all_of(realism.begin(), realism.end(), [](const RealismRow& r) { return r.inside; });
}

std::string FormatBenchmarkStats(const BenchmarkStats& s) {
  std::string out;
  out += fmt::format("# Benchmark statistics (preset {}, seed {})\n\n", s.preset.empty() ? "?" : s.preset,
                     s.seed.empty() ? "?" : s.seed);
  out += "| split | scans | sub-scenes | pairs | non-overlapping pairs |\n|---|---|---|---|---|\n";
  for (const char* split : kSplits) {
    const SplitStats& ss = s.splits.at(split);
    out += fmt::format("| {} | {} | {} | {} | {} |\n", split, ss.scans, ss.subscenes, ss.pairs, ss.non_overlapping_pairs);
  }
  out += "\nPaper (real 3RScan): 1335 scans (1178 train, 157 test), 6731 train / 843 test sub-scenes, "
         "15102 / 1932 pairs.\n\n";
  out += "## Scans (3DSSG files)\n\n";
  out += fmt::format("- objects per scan: {}  | real: median 27, p10 12, p90 48\n", Dist(s.objects_per_scan));
  out += fmt::format("- points per scan: {}\n", Dist(s.points_per_scan));
  out += fmt::format("- relationships per object: {:.2f}  | real: 10-13\n", s.relationships_per_object);
  out += fmt::format("- relationships per scan: {}  | real: 240-355 for 24-28 objects\n", Dist(s.relationships_per_scan));
  out += fmt::format("- attribute words per object: {:.2f}  | real: 2.3-3.0\n", s.attribute_words_per_object);
  out += fmt::format("- objects with a look-alike (same label and words) in their scan, walls aside: {:.1f}%\n",
                     100.0 * s.lookalike_fraction);
  out += "\n| label | share | real |\n|---|---|---|\n";
  std::vector<std::pair<double, std::string>> labels;
  for (const auto& [k, v] : s.label_shares) labels.push_back({v, k});
  std::sort(labels.rbegin(), labels.rend());
  for (const auto& [v, k] : labels) {
    std::string real = "";
    for (const auto& r : kRealLabels) {
      if (k == r.name) real = fmt::format("{:.1f}%", r.percent);
    }
    out += fmt::format("| {} | {:.1f}% | {} |\n", k, 100.0 * v, real);
  }
  out += "\n| predicate | share | real |\n|---|---|---|\n";
  std::vector<std::pair<double, std::string>> preds;
  for (const auto& [k, v] : s.predicate_shares) preds.push_back({v, k});
  std::sort(preds.rbegin(), preds.rend());
  for (const auto& [v, k] : preds) {
    std::string real = "";
    for (const auto& r : kRealPredicates) {
      if (k == r.name) real = fmt::format("{:.1f}%", r.percent);
    }
    out += fmt::format("| {} | {:.1f}% | {} |\n", k, 100.0 * v, real);
  }
  out += "\nattribute kinds (share of words; real order: lexical, color, texture, shape, material, state, size, other):";
  std::vector<std::pair<double, std::string>> kinds;
  for (const auto& [k, v] : s.attribute_kind_shares) kinds.push_back({v, k});
  std::sort(kinds.rbegin(), kinds.rend());
  for (const auto& [v, k] : kinds) out += fmt::format(" {} {:.1f}%", k, 100.0 * v);
  out += "\n\n## Sub-scenes (data.npy + 3DSSG-style graphs)\n\n";
  out += fmt::format("- points per sub-scene: {}  | real: 21k-27k\n", Dist(s.points_per_subscene));
  out += fmt::format("- objects per sub-scene: {}  | real: 23-35\n", Dist(s.objects_per_subscene));
  out += fmt::format("- objects with >= 50 points per sub-scene: {}\n", Dist(s.present_objects_per_subscene));
  out += fmt::format("- extent (m, larger horizontal side): {}  | real: 3-7 m across\n", Dist(s.subscene_extent, 2));
  out += fmt::format("- points per object, pooled: {}\n", Dist(s.points_per_object));
  out += fmt::format("- per sub-scene median points per object: {}  | real: 250-925\n", Dist(s.subscene_median_points));
  out += fmt::format("- per sub-scene minimum points per object: {}  | real: 3-10\n", Dist(s.subscene_min_points));
  out += fmt::format("- per sub-scene maximum points per object: {}  | real: 2k-4k\n", Dist(s.subscene_max_points));
  out += fmt::format("- relationships per object (sub-scenes): {:.2f}\n", s.subscene_relationships_per_object);
  out += "\n## Realism (generated next to real 3RScan sub-scans and 3DSSG annotations)\n\n";
  out += "| statistic | generated | real | tolerance | inside |\n|---|---|---|---|---|\n";
  for (const RealismRow& r : s.realism) {
    out += fmt::format("| {} | {:.3f}{} | {} | {:.3f}-{:.3f} | {} |\n", r.name, r.value,
                       r.detail.empty() ? "" : " (" + r.detail + ")", r.real, r.lo, r.hi, r.inside ? "yes" : "**no**");
  }
  out += fmt::format("\nAll realism rows inside their tolerance: {}\n", s.RealismInside() ? "yes" : "no");
  out += "\n## Pairs\n\n";
  out += fmt::format("- anchors per pair: {}\n", Dist(s.anchors_per_pair));
  out += "- overlap histogram:";
  for (std::size_t b = 0; b < s.overlap_histogram.size(); ++b) {
    out += fmt::format(" [{:.1f},{:.1f}) {}", 0.1 * static_cast<double>(b), 0.1 * static_cast<double>(b + 1), s.overlap_histogram[b]);
  }
  out += "\n";
  return out;
}

std::string BenchmarkStatsJson(const BenchmarkStats& s) {
  Json j;
  j["preset"] = s.preset;
  j["seed"] = s.seed;
  Json splits = Json::object();
  for (const auto& [name, ss] : s.splits) {
    splits[name] = {{"scans", ss.scans}, {"subscenes", ss.subscenes}, {"pairs", ss.pairs},
                    {"non_overlapping_pairs", ss.non_overlapping_pairs}};
  }
  j["splits"] = splits;
  j["scans"] = {{"objects_per_scan", DistJson(s.objects_per_scan)},
                {"points_per_scan", DistJson(s.points_per_scan)},
                {"relationships_per_object", s.relationships_per_object},
                {"relationships_per_scan", DistJson(s.relationships_per_scan)},
                {"attribute_words_per_object", s.attribute_words_per_object},
                {"lookalike_fraction", s.lookalike_fraction},
                {"label_shares", s.label_shares},
                {"predicate_shares", s.predicate_shares},
                {"attribute_kind_shares", s.attribute_kind_shares}};
  j["subscenes"] = {{"points_per_subscene", DistJson(s.points_per_subscene)},
                    {"objects_per_subscene", DistJson(s.objects_per_subscene)},
                    {"present_objects_per_subscene", DistJson(s.present_objects_per_subscene)},
                    {"extent_m", DistJson(s.subscene_extent)},
                    {"points_per_object", DistJson(s.points_per_object)},
                    {"median_points_per_object", DistJson(s.subscene_median_points)},
                    {"min_points_per_object", DistJson(s.subscene_min_points)},
                    {"max_points_per_object", DistJson(s.subscene_max_points)},
                    {"relationships_per_object", s.subscene_relationships_per_object}};
  j["pairs"] = {{"overlap_histogram", s.overlap_histogram}, {"anchors_per_pair", DistJson(s.anchors_per_pair)}};
  Json rows = Json::array();
  for (const RealismRow& r : s.realism) {
    Json row = {{"key", r.key}, {"name", r.name}, {"value", r.value}, {"real", r.real},
                {"tolerance", {r.lo, r.hi}}, {"inside", r.inside}};
    if (!r.detail.empty()) row["detail"] = r.detail;
    rows.push_back(std::move(row));
  }
  j["realism"] = {{"rows", rows}, {"all_inside", s.RealismInside()},
                  {"pairs_measured_per_split", kRealismPairsPerSplit}};
  Json real;
  real["paper"] = {{"scans", 1335}, {"train_scans", 1178}, {"test_scans", 157},
                   {"train_subscenes", 6731}, {"test_subscenes", 843}, {"train_pairs", 15102}, {"test_pairs", 1932}};
  real["objects_per_scan"] = {{"median", 27}, {"p10", 12}, {"p90", 48}};
  real["relationships_per_object"] = {10, 13};
  real["attribute_words_per_object"] = {2.3, 3.0};
  real["points_per_subscene"] = {21000, 27000};
  real["objects_per_subscene"] = {23, 35};
  real["extent_m"] = {3, 7};
  real["median_points_per_object"] = {250, 925};
  real["min_points_per_object"] = {3, 10};
  real["max_points_per_object"] = {2000, 4000};
  Json rl = Json::object();
  for (const auto& r : kRealLabels) rl[r.name] = r.percent / 100.0;
  real["label_shares"] = rl;
  Json rp = Json::object();
  for (const auto& r : kRealPredicates) rp[r.name] = r.percent / 100.0;
  real["predicate_shares"] = rp;
  j["real_3rscan"] = real;
  return j.dump(2) + "\n";
}

}  // namespace sgalign

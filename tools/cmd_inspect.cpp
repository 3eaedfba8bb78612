// `sgalign inspect FILE... [--json] [--top N]`: what a file holds, as LoadAnyInput
// (sgalign/io/load_any.h) reads it. Per input: the detected format and, per scene, objects,
// points, relationships, the most frequent labels, attribute words and the bounding box; for a
// graph-only scene (objects without points) how many objects have a centroid or a box, the
// first --top objects with theirs, and the bounding box of those; for a cloud-only input: points,
// colour and bounding box. Every input is reported; any that fails to
// load is named on stderr ("inspect: <file>: <reason>") and makes the exit code 1.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sgalign/io/load_any.h"
#include "tools/commands.h"

namespace sgalign::cli {
namespace {

using Json = nlohmann::ordered_json;

struct InspectOptions {
  std::vector<std::string> files;
  bool json = false;
  std::size_t top_labels = 10;
};

struct BoundingBox {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f max = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  bool empty = true;

  void Add(const Eigen::Vector3f& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
    empty = false;
  }
  void Add(const PointCloud& cloud) {
    for (const Eigen::Vector3f& p : cloud.xyz) Add(p);
  }
  // A graph-only object: its box's corners, else its centroid.
  void AddPlacement(const SceneObject& o) {
    if (o.box) {
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3f sign((corner & 1) ? 0.5F : -0.5F, (corner & 2) ? 0.5F : -0.5F,
                                   (corner & 4) ? 0.5F : -0.5F);
        Add(o.box->centre + o.box->rotation * sign.cwiseProduct(o.box->size));
      }
    } else if (o.centroid) {
      Add(*o.centroid);
    }
  }
};

// Where a graph-only object is, for the listing.
struct PlacedObject {
  std::int32_t id = 0;
  std::string label;
  std::optional<Eigen::Vector3f> centroid;
  std::optional<ObjectBox> box;
};

struct SceneSummary {
  std::string scene_id;
  std::size_t objects = 0;
  std::size_t points = 0;  // object points
  std::size_t relationships = 0;
  std::size_t attribute_words = 0;
  bool colour = false;  // every object has colour
  std::size_t distinct_labels = 0;
  std::vector<std::pair<std::string, std::size_t>> top_labels;  // most frequent first
  BoundingBox bbox;  // of the object points, else of the scan cloud
  std::optional<std::size_t> scan_cloud_points;
  std::size_t unassigned_points = 0;  // scan-cloud points in no object
  bool graph_only = false;            // no object has points
  std::size_t with_centroid = 0;      // objects without points that have a centroid
  std::size_t with_box = 0;           // ... a box
  std::vector<PlacedObject> placed;   // the first `top` objects without points, in file order
};

SceneSummary Summarise(const SceneGraph& g, std::size_t top) {
  SceneSummary s;
  s.scene_id = g.scene_id;
  s.objects = g.objects.size();
  s.points = g.TotalObjectPoints();
  s.relationships = g.relationships.size();
  s.colour = !g.objects.empty();
  std::map<std::string, std::size_t> counts;
  for (const SceneObject& o : g.objects) {
    for (const auto& [kind, words] : o.attributes) s.attribute_words += words.size();
    ++counts[o.label];
    s.colour = s.colour && o.points.has_color();
    s.bbox.Add(o.points);
  }
  s.graph_only = !g.objects.empty() && g.IsGraphOnly();
  for (const SceneObject& o : g.objects) {
    if (!o.points.empty()) continue;
    s.with_centroid += o.centroid ? 1 : 0;
    s.with_box += o.box ? 1 : 0;
    if (s.graph_only) s.bbox.AddPlacement(o);
    if (s.placed.size() < top) s.placed.push_back({o.id, o.label, o.centroid, o.box});
  }
  s.distinct_labels = counts.size();
  s.top_labels.assign(counts.begin(), counts.end());
  std::stable_sort(s.top_labels.begin(), s.top_labels.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  if (s.top_labels.size() > top) s.top_labels.resize(top);
  if (g.scan_cloud) {
    s.scan_cloud_points = g.scan_cloud->points.size();
    if (s.bbox.empty) s.bbox.Add(g.scan_cloud->points);
    if (g.scan_cloud->object_ids.size() == g.scan_cloud->points.size()) {
      std::map<std::int32_t, bool> known;
      for (const SceneObject& o : g.objects) known[o.id] = true;
      for (std::int32_t id : g.scan_cloud->object_ids) {
        s.unassigned_points += known.count(id) ? 0 : 1;
      }
    }
  }
  return s;
}

std::string Vec(const Eigen::Vector3f& v) {
  return fmt::format("({:.3f}, {:.3f}, {:.3f})", v.x(), v.y(), v.z());
}

// A coordinate as the shortest decimal that reads back as the same float (not the float's
// exact double expansion, 0.8999999761581421 for 0.9F).
double Shortest(float v) { return std::stod(fmt::format("{}", v)); }

Json VecJson(const Eigen::Vector3f& v) {
  return Json::array({Shortest(v.x()), Shortest(v.y()), Shortest(v.z())});
}

// "1 point", "2 points".
std::string Count(std::size_t n, std::string_view noun) {
  return fmt::format("{} {}{}", n, noun, n == 1 ? "" : "s");
}

Json BoxJson(const BoundingBox& b) {
  if (b.empty) return nullptr;
  return Json{{"min", VecJson(b.min)}, {"max", VecJson(b.max)}};
}

// "chair 2: at (1.000, 2.000, 0.450), box 0.600 x 0.400 x 0.900 m".
std::string PlacedText(const PlacedObject& o) {
  std::string text = fmt::format("{} {}:", o.label, o.id);
  if (o.centroid) text += " at " + Vec(*o.centroid);
  if (o.box) {
    text += fmt::format("{} box {:.3f} x {:.3f} x {:.3f} m", o.centroid ? "," : "", o.box->size.x(),
                        o.box->size.y(), o.box->size.z());
    if (!o.centroid) text += " at " + Vec(o.box->centre);
  }
  if (!o.centroid && !o.box) text += " not placed";
  return text;
}

Json PlacedJson(const PlacedObject& o) {
  Json j{{"id", o.id}, {"label", o.label}};
  if (o.centroid) j["centroid"] = VecJson(*o.centroid);
  if (o.box) {
    Json rotation = Json::array();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) rotation.push_back(Shortest(o.box->rotation(r, c)));
    }
    j["box"] = Json{{"centre", VecJson(o.box->centre)},
                    {"size", VecJson(o.box->size)},
                    {"rotation", std::move(rotation)}};
  }
  return j;
}

std::string BoxText(const BoundingBox& b) {
  if (b.empty) return "none (no points)";
  const Eigen::Vector3f size = b.max - b.min;
  return fmt::format("{} .. {}, size {:.3f} x {:.3f} x {:.3f} m", Vec(b.min), Vec(b.max), size.x(),
                     size.y(), size.z());
}

void PrintText(const LoadedInput& in, const InspectOptions& options) {
  if (in.cloud) {
    BoundingBox box;
    box.Add(*in.cloud);
    fmt::print("{}: {}, point cloud: {}, colour {}\n  bbox: {}\n", in.path, in.format,
               Count(in.cloud->size(), "point"), in.cloud->has_color() ? "yes" : "no",
               BoxText(box));
    return;
  }
  fmt::print("{}: {}, {}\n", in.path, in.format, Count(in.scenes.size(), "scene"));
  for (const std::string& note : in.notes) fmt::print("  note: {}\n", note);
  for (const SceneGraph& g : in.scenes) {
    const SceneSummary s = Summarise(g, options.top_labels);
    fmt::print("  scene {}: {}, {}, {}, {}, colour {}\n",
               s.scene_id.empty() ? "<unnamed>" : s.scene_id, Count(s.objects, "object"),
               Count(s.points, "point"), Count(s.relationships, "relationship"),
               Count(s.attribute_words, "attribute word"), s.colour ? "yes" : "no");
    std::vector<std::string> labels;
    for (const auto& [label, n] : s.top_labels) labels.push_back(fmt::format("{} {}", label, n));
    fmt::print("    labels ({} distinct): {}\n", s.distinct_labels, fmt::join(labels, ", "));
    if (s.graph_only) {
      fmt::print("    graph only: {} with a centroid, {} with a box\n",
                 Count(s.with_centroid, "object"), Count(s.with_box, "object"));
      if (s.with_centroid + s.with_box > 0) {  // else every line would say "not placed"
        for (const PlacedObject& o : s.placed) fmt::print("      {}\n", PlacedText(o));
        if (s.placed.size() < s.objects) {
          fmt::print("      ... {} more\n", s.objects - s.placed.size());
        }
      }
      fmt::print("    bbox: {}\n", s.bbox.empty ? "none (no points, centroids or boxes)"
                                                : BoxText(s.bbox) + " (of centroids and boxes)");
    } else {
      fmt::print("    bbox: {}\n", BoxText(s.bbox));
    }
    if (s.scan_cloud_points) {
      fmt::print("    scan cloud: {} ({} in no object)\n", Count(*s.scan_cloud_points, "point"),
                 s.unassigned_points);
    }
  }
}

Json InputJson(const LoadedInput& in, const InspectOptions& options) {
  Json j{{"path", in.path}, {"format", in.format}};
  if (in.cloud) {
    BoundingBox box;
    box.Add(*in.cloud);
    j["cloud"] = Json{
        {"points", in.cloud->size()}, {"colour", in.cloud->has_color()}, {"bbox", BoxJson(box)}};
    return j;
  }
  j["notes"] = in.notes;
  Json scenes = Json::array();
  for (const SceneGraph& g : in.scenes) {
    const SceneSummary s = Summarise(g, options.top_labels);
    Json labels = Json::array();
    for (const auto& [label, n] : s.top_labels) {
      labels.push_back(Json{{"label", label}, {"count", n}});
    }
    Json scene{{"scene_id", s.scene_id},
               {"objects", s.objects},
               {"points", s.points},
               {"relationships", s.relationships},
               {"attribute_words", s.attribute_words},
               {"colour", s.colour},
               {"distinct_labels", s.distinct_labels},
               {"top_labels", labels},
               {"bbox", BoxJson(s.bbox)}};
    if (s.graph_only) {
      Json placed = Json::array();
      for (const PlacedObject& o : s.placed) placed.push_back(PlacedJson(o));
      scene["graph_only"] = Json{{"objects_with_centroid", s.with_centroid},
                                 {"objects_with_box", s.with_box},
                                 {"first_objects", std::move(placed)}};
    }
    if (s.scan_cloud_points) {
      scene["scan_cloud"] =
          Json{{"points", *s.scan_cloud_points}, {"points_in_no_object", s.unassigned_points}};
    }
    scenes.push_back(std::move(scene));
  }
  j["scenes"] = std::move(scenes);
  return j;
}

int RunInspect(const InspectOptions& options) {
  int exit_code = 0;
  Json inputs = Json::array();
  Json errors = Json::array();
  for (const std::string& file : options.files) {
    auto loaded = LoadAnyInput(file);
    if (!loaded.ok()) {
      fmt::print(stderr, "inspect: {}\n", loaded.status().message());
      errors.push_back(Json{{"path", file}, {"error", loaded.status().message()}});
      exit_code = 1;
      continue;
    }
    if (options.json) {
      inputs.push_back(InputJson(*loaded, options));
    } else {
      PrintText(*loaded, options);
    }
  }
  if (options.json) {
    Json out{{"inputs", std::move(inputs)}};
    if (!errors.empty()) out["errors"] = std::move(errors);
    fmt::print("{}\n", out.dump(2, ' ', false, Json::error_handler_t::replace));
  }
  std::fflush(stdout);
  return exit_code;
}

}  // namespace

void AddInspectCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<InspectOptions>();
  CLI::App* cmd = app.add_subcommand(
      "inspect",
      "Describe scene-graph and point-cloud files: project JSON, 3DSSG objects.json / "
      "relationships.json, networkx node-link JSON, 3RScan labelled PLY, data.npy, plain PLY");
  cmd->add_option("files", options->files, "files to inspect (format detected from content)")
      ->required();
  cmd->add_flag("--json", options->json, "print machine-readable JSON on stdout");
  cmd->add_option(
         "--top", options->top_labels,
         "how many of the most frequent labels (and of a graph-only scene's objects) to list")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->callback([options, exit_code] { *exit_code = RunInspect(*options); });
}

}  // namespace sgalign::cli

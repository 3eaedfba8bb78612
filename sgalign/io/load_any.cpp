#include "sgalign/io/load_any.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>
#include <unordered_set>

#include <fmt/format.h>

#include "sgalign/io/file_io.h"
#include "sgalign/io/json_util.h"
#include "sgalign/io/labelled_cloud.h"
#include "sgalign/io/node_link_document.h"
#include "sgalign/io/npy.h"
#include "sgalign/io/ply.h"
#include "sgalign/io/rscan.h"
#include "sgalign/io/scene_json_document.h"

namespace sgalign {
namespace {

namespace fs = std::filesystem;

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// The first bytes of the file, to tell formats apart.
StatusOr<std::string> ReadPrefix(const fs::path& file, std::size_t n) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return NotFound("{}: file does not exist", file.string());
  if (!fs::is_regular_file(file, ec)) {
    return InvalidArgument("{}: not a regular file", file.string());
  }
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) {
    return IoError("{}: cannot open: {}", file.string(), std::strerror(errno));
  }
  std::string prefix(n, '\0');
  prefix.resize(std::fread(prefix.data(), 1, n, f));
  std::fclose(f);
  return prefix;
}

Status CheckCloud(const PointCloud& cloud, const ValidationLimits& limits) {
  if (cloud.size() > limits.max_total_points) {
    return ResourceExhausted("{} points exceed the limit of {}", cloud.size(),
                             limits.max_total_points);
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.xyz[i];
    if (!p.allFinite()) {
      return InvalidArgument("point {} has a non-finite coordinate ({}, {}, {})", i, p.x(), p.y(),
                             p.z());
    }
    if (p.cwiseAbs().maxCoeff() > limits.max_abs_coordinate) {
      return InvalidArgument("point {} has a coordinate beyond {} m", i, limits.max_abs_coordinate);
    }
  }
  return Status::Ok();
}

// The scan folder's name for files with their standard 3RScan / data.npy name, else the stem.
std::string SceneIdFor(const fs::path& file) {
  const std::string name = file.filename().string();
  if ((name == kRScanLabelledMeshFile || name == kSubscanDumpFile) &&
      !file.parent_path().filename().empty()) {
    return file.parent_path().filename().string();
  }
  return file.stem().string();
}

StatusOr<LoadedInput> SceneFromLabelledCloud(const fs::path& file, LabelledCloud cloud,
                                             std::string_view format,
                                             const ValidationLimits& limits) {
  LoadedInput in;
  in.format = std::string(format);
  SceneGraph g = SceneGraphFromLabelledCloud(cloud, SceneIdFor(file));
  SGALIGN_RETURN_IF_ERROR(ValidateSceneGraph(g, limits).WithContext(file.string()));
  in.notes.push_back(
      "objects from objectId; no objects.json, so labels are the NYU40 class names (else RIO27, "
      "Eigen13, object-<globalId>)");
  in.scenes.push_back(std::move(g));
  return in;
}

StatusOr<LoadedInput> LoadPly(const fs::path& file, const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(LabelledCloud cloud, ReadPlyVertices(file));
  if (!cloud.object_id.empty()) {
    return SceneFromLabelledCloud(file, std::move(cloud), kFormatLabelledPly, limits);
  }
  SGALIGN_RETURN_IF_ERROR(CheckCloud(cloud.points, limits).WithContext(file.string()));
  LoadedInput in;
  in.format = std::string(kFormatPly);
  in.cloud = std::move(cloud.points);
  return in;
}

StatusOr<LoadedInput> LoadNpy(const fs::path& file, const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(NpyArray array, ReadNpy(file));
  if (!array.fields.empty()) {
    auto cloud = SubscanFromNpy(array);
    if (!cloud.ok()) return cloud.status().WithContext(file.string());
    return SceneFromLabelledCloud(file, std::move(*cloud), kFormatSubscanNpy, limits);
  }
  const bool points = array.shape.size() == 2 && array.shape[1] == 3 &&
                      (array.descr == "<f4" || array.descr == "<f8");
  if (!points) {
    return InvalidArgument(
        "{}: a .npy of dtype {} and {} dimensions is neither a sub-scan dump "
        "nor an (N, 3) float point array",
        file.string(), array.descr, array.shape.size());
  }
  LoadedInput in;
  in.format = std::string(kFormatPointsNpy);
  PointCloud cloud;
  cloud.xyz.resize(array.shape[0]);
  const bool f64 = array.descr == "<f8";
  for (std::size_t i = 0; i < cloud.xyz.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const std::size_t at = (i * 3 + static_cast<std::size_t>(k)) * (f64 ? 8 : 4);
      if (f64) {
        double v = 0;
        std::memcpy(&v, array.data.data() + at, 8);
        cloud.xyz[i][k] = static_cast<float>(v);
      } else {
        std::memcpy(&cloud.xyz[i][k], array.data.data() + at, 4);
      }
    }
  }
  SGALIGN_RETURN_IF_ERROR(CheckCloud(cloud, limits).WithContext(file.string()));
  in.cloud = std::move(cloud);
  return in;
}

// The scan's cloud under the first root that has one; empty when none has.
fs::path FindScanCloud(const std::vector<fs::path>& roots, const std::string& scan) {
  for (const fs::path& root : roots) {
    const fs::path p = RScanCloudPath(root, scan);
    if (Exists(p)) return p;
  }
  return {};
}

// <root>/<scan>/semseg.v2.json under the first root that has it; empty when none has.
fs::path FindScanSemseg(const std::vector<fs::path>& roots, const std::string& scan) {
  for (const fs::path& root : roots) {
    const fs::path p = root / scan / kRScanSemsegFile;
    if (Exists(p)) return p;
  }
  return {};
}

// Gives the objects without points of a scan loaded as a graph only their semseg box and
// centroid, when the scan folder has a semseg.v2.json; notes what it did.
Status AttachSemsegBoxes(const std::vector<fs::path>& roots, const ValidationLimits& limits,
                         SceneGraph& g, std::vector<std::string>& notes) {
  const fs::path semseg = FindScanSemseg(roots, g.scene_id);
  if (semseg.empty()) return Status::Ok();
  SGALIGN_ASSIGN_OR_RETURN(auto boxes, ReadRScanSemsegBoxes(semseg));
  std::size_t placed = 0;
  for (SceneObject& o : g.objects) {
    const auto it = boxes.find(o.id);
    if (!o.points.empty() || it == boxes.end()) continue;
    o.box = it->second;
    o.centroid = it->second.centre;
    ++placed;
  }
  notes.push_back(fmt::format("scan {}: boxes of {} of {} objects from {}", g.scene_id, placed,
                              g.objects.size(), semseg.string()));
  return ValidateSceneGraph(g, limits).WithContext(semseg.string());
}

StatusOr<LoadedInput> LoadRScan(const fs::path& file, const json_io::Json& doc,
                                const ValidationLimits& limits) {
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  LoadedInput in;
  in.format = std::string(kFormatRScan);
  // Which of the two files was given: relationships.json entries carry "relationships" (and
  // may carry an "objects" map of id to label), objects.json entries an "objects" array only.
  const json_io::Json& scans = doc["scans"];
  const bool is_relationships = scans.is_array() && !scans.empty() && scans[0].is_object() &&
                                scans[0].contains("relationships");
  fs::path objects = file;
  fs::path relationships = dir / "relationships.json";
  if (is_relationships) {
    objects = dir / "objects.json";
    relationships = file;
    if (!Exists(objects)) {
      return NotFound("{}: a 3DSSG relationships file; objects.json was not found next to it ({})",
                      file.string(), objects.string());
    }
  }
  if (Exists(relationships)) {
    in.notes.push_back("objects from " + objects.string() + ", relationships from " +
                       relationships.string());
  } else {
    in.notes.push_back("no relationships.json next to " + objects.string() + ": no relationships");
    relationships.clear();
  }
  // The benchmark layout (docs/benchmark-data.md) keeps DIR/3DSSG/objects.json beside the scan
  // folders of DIR/3RScan/<scan>/.
  const std::vector<fs::path> roots = {dir,
                                       dir / "scans",
                                       dir / "scenes",
                                       dir / "..",
                                       dir / ".." / "scans",
                                       dir / ".." / "scenes",
                                       dir / ".." / "3RScan"};
  RScanLoadOptions options;
  options.limits = limits;
  std::unordered_set<std::string> graph_only;  // scans without a cloud
  auto scenes = LoadRScanScenes(
      objects, relationships,
      [&roots, &graph_only](const std::string& scan) {
        fs::path cloud = FindScanCloud(roots, scan);
        if (cloud.empty()) graph_only.insert(scan);
        return cloud;
      },
      options);
  if (!scenes.ok()) return scenes.status();
  std::vector<std::string> searched;
  for (const fs::path& root : roots) searched.push_back(root.string());
  for (SceneGraph& g : *scenes) {
    if (!graph_only.contains(g.scene_id)) continue;
    in.notes.push_back(fmt::format(
        "scan {}: no cloud (looked for {}/{} and {}/{} under {}): loaded as a graph only",
        g.scene_id, g.scene_id, kRScanLabelledMeshFile, g.scene_id, kSubscanDumpFile,
        fmt::join(searched, ", ")));
    SGALIGN_RETURN_IF_ERROR(AttachSemsegBoxes(roots, limits, g, in.notes));
  }
  in.scenes = std::move(*scenes);
  return in;
}

StatusOr<LoadedInput> LoadJson(const fs::path& file, const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(file));
  auto doc = json_io::ParseJson(text);
  if (!doc.ok()) return doc.status().WithContext(file.string());
  if (doc->is_object() && doc->contains("scans")) return LoadRScan(file, *doc, limits);
  if (IsNodeLinkDocument(*doc)) {
    auto scene = SceneFromNodeLinkDocument(*doc, file.stem().string(), limits);
    if (!scene.ok()) return scene.status().WithContext(file.string());
    LoadedInput in;
    in.format = std::string(kFormatNodeLink);
    in.scenes.push_back(std::move(scene->scene));
    in.notes = std::move(scene->notes);
    return in;
  }
  auto scenes = SceneGraphsFromJsonDocument(*doc, limits);
  if (!scenes.ok()) return scenes.status().WithContext(file.string());
  LoadedInput in;
  in.format = std::string(kFormatSceneGraphJson);
  in.scenes = std::move(*scenes);
  return in;
}

}  // namespace

StatusOr<LoadedInput> LoadAnyInput(const std::filesystem::path& path,
                                   const ValidationLimits& limits) {
  SGALIGN_ASSIGN_OR_RETURN(std::string prefix, ReadPrefix(path, 64));
  StatusOr<LoadedInput> loaded = InvalidArgument("{}: unrecognised file format", path.string());
  const std::size_t first = prefix.find_first_not_of(" \t\r\n\xEF\xBB\xBF");
  if (prefix.rfind("ply\n", 0) == 0 || prefix.rfind("ply\r\n", 0) == 0) {
    loaded = LoadPly(path, limits);
  } else if (prefix.rfind("\x93NUMPY", 0) == 0) {
    loaded = LoadNpy(path, limits);
  } else if (first != std::string::npos && prefix[first] == '{') {
    loaded = LoadJson(path, limits);
  } else if (prefix.empty()) {
    return InvalidArgument("{}: empty file", path.string());
  } else {
    return InvalidArgument("{}: unrecognised file format (not PLY, .npy or JSON)", path.string());
  }
  if (!loaded.ok()) return loaded.status();
  loaded->path = path.string();
  return loaded;
}

}  // namespace sgalign

// Writers of the benchmark files that are not 3RScan/3DSSG formats (those go through sgalign/io):
// trajectory.txt, 3RScan.json (scans and rescans with their changes), id lists, pair files,
// moved_transforms.json and manifest.json. docs/benchmark-data.md documents every file; the
// reader is sgalign/dataset.
//
// All writers replace their target atomically (sgalign/io/file_io.h) and produce the same bytes
// for the same input. Failure: UNAVAILABLE naming the file.
// Thread-safety: no shared state.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sgalign/core/status.h"
#include "sgalign/generator/camera.h"
#include "sgalign/generator/rescans.h"

namespace sgalign::generator {

// One scan of 3RScan.json. For a reference scan reference_id == scan_id and the changes are
// empty; for a rescan `to_reference` maps rescan coordinates onto the reference scan and the
// moved transforms are expressed in the reference scan's frame.
struct ScanRecord {
  std::string scan_id;
  std::string reference_id;
  std::string split;
  std::string room_type;
  Eigen::Matrix4f to_reference = Eigen::Matrix4f::Identity();
  RescanChanges changes;
};

struct PairRecord {
  std::string src;
  std::string ref;
  double overlap = 0.0;
  std::vector<std::int32_t> anchor_ids;
};

// "# ..." header lines (frame convention, intrinsics), then one line per frame:
// "<index> r00 r01 r02 r03 r10 ... r33" (camera-to-world, row-major, scan frame).
Status WriteTrajectory(const std::filesystem::path& file,
                       const std::vector<Eigen::Isometry3f>& camera_to_world,
                       const PinholeCamera& camera);
Status WriteRScanIndex(const std::filesystem::path& file, const std::vector<ScanRecord>& scans);
Status WriteIdList(const std::filesystem::path& file, const std::vector<std::string>& ids);
Status WritePairs(const std::filesystem::path& file, const std::vector<PairRecord>& pairs);
Status WriteMovedTransforms(const std::filesystem::path& file,
                            const std::vector<std::pair<std::string, Eigen::Matrix4f>>& transforms);
// `manifest_json` is the document to write (built by the generator).
Status WriteTextFile(const std::filesystem::path& file, const std::string& text);

// A 4x4 matrix as 16 numbers, row-major (each float converted to double exactly).
std::vector<double> RowMajor(const Eigen::Matrix4f& m);

}  // namespace sgalign::generator

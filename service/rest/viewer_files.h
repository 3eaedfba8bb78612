// The map viewer's static files: the page the REST gateway serves at /viewer (index.html), its
// script and style (service/rest/viewer/) and the three.js build they draw with (Debian's
// libjs-three), which the build copies into one folder next to sgalign-server
// (build/service/viewer/, target sgalign_viewer) and `cmake --install` puts in
// <prefix>/share/sgalign/viewer/. docs/service.md, "Map viewer".
//
//   folder: the --viewer-dir flag, else the first of DefaultViewerDirs() that holds index.html
//   files: every regular file of that folder (not its sub-folders) whose name is made of
//     A-Z a-z 0-9 . _ - and ends in .html, .js, .css, .svg, .png or .ico, read once at load
//
// Thread-safety: a loaded ViewerFiles is immutable and may be read from any thread. The free
// functions have no shared state (they read the file system).
// Failure: NOT_FOUND for a folder without index.html, IO_ERROR for a file that cannot be read,
// RESOURCE_EXHAUSTED past kMaxViewerFileBytes.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "sgalign/core/status.h"

namespace sgalign::service {

inline constexpr std::size_t kMaxViewerFileBytes = std::size_t{16} << 20;

struct ViewerFile {
  std::string content;
  std::string content_type;  // e.g. "application/javascript; charset=utf-8"
};

class ViewerFiles {
 public:
  static StatusOr<ViewerFiles> Load(const std::filesystem::path& dir);

  // The file called `name` (no folder part), or nullptr.
  const ViewerFile* Find(std::string_view name) const;
  const ViewerFile& index() const { return *Find("index.html"); }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::map<std::string, ViewerFile, std::less<>> files_;
};

// Where the viewer is looked for without --viewer-dir, as the shipped models are
// (sgalign/model/shipped_models.h): `viewer/` beside the executable (the build tree:
// build/service/viewer), then the installed layout <exe>/../share/sgalign/viewer.
std::vector<std::filesystem::path> DefaultViewerDirs();

// The first of `dirs` that holds index.html; empty when none does.
std::filesystem::path FindViewerDir(
    const std::vector<std::filesystem::path>& dirs = DefaultViewerDirs());

}  // namespace sgalign::service

#include "service/rest/viewer_files.h"

#include <fstream>
#include <sstream>
#include <system_error>

namespace sgalign::service {
namespace {

namespace fs = std::filesystem;

// The content type of a servable file name, or empty for a name the viewer does not serve.
std::string ContentTypeOf(std::string_view name) {
  if (name.empty() || name.front() == '.') return "";
  for (char c : name) {
    const bool plain = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-';
    if (!plain) return "";
  }
  const auto ends_with = [name](std::string_view suffix) {
    return name.size() > suffix.size() && name.substr(name.size() - suffix.size()) == suffix;
  };
  if (ends_with(".html")) return "text/html; charset=utf-8";
  // Not text/javascript: httplib would compress it with brotli on every request, about a
  // second for three.js (rest_gateway.cpp, kJsonType).
  if (ends_with(".js")) return "application/javascript; charset=utf-8";
  if (ends_with(".css")) return "text/css; charset=utf-8";
  if (ends_with(".svg")) return "image/svg+xml";
  if (ends_with(".png")) return "image/png";
  if (ends_with(".ico")) return "image/x-icon";
  return "";
}

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

StatusOr<ViewerFiles> ViewerFiles::Load(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / "index.html", ec)) {
    return NotFound("viewer folder {}: no index.html there", dir.string());
  }
  ViewerFiles viewer;
  viewer.dir_ = dir;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    std::string type = ContentTypeOf(name);
    if (type.empty() || !entry.is_regular_file(ec)) continue;
    if (entry.file_size(ec) > kMaxViewerFileBytes) {
      return ResourceExhausted("viewer file {} is larger than {} bytes", entry.path().string(),
                               kMaxViewerFileBytes);
    }
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream content;
    content << in.rdbuf();
    if (!in.good() && !in.eof())
      return IoError("cannot read viewer file {}", entry.path().string());
    viewer.files_[name] = ViewerFile{std::move(content).str(), std::move(type)};
  }
  if (ec) return IoError("cannot list viewer folder {}: {}", dir.string(), ec.message());
  return viewer;
}

const ViewerFile* ViewerFiles::Find(std::string_view name) const {
  const auto it = files_.find(name);
  return it == files_.end() ? nullptr : &it->second;
}

std::vector<fs::path> DefaultViewerDirs() {
  const fs::path exe_dir = ExecutableDir();
  if (exe_dir.empty()) return {};
  return {exe_dir / "viewer", exe_dir / ".." / "share" / "sgalign" / "viewer"};
}

fs::path FindViewerDir(const std::vector<fs::path>& dirs) {
  for (const fs::path& dir : dirs) {
    std::error_code ec;
    if (fs::is_regular_file(dir / "index.html", ec)) {
      fs::path canonical = fs::weakly_canonical(dir, ec);
      return ec ? dir : canonical;
    }
  }
  return {};
}

}  // namespace sgalign::service

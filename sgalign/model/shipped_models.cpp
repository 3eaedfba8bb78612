#include "sgalign/model/shipped_models.h"

#include <string>
#include <system_error>

#include "sgalign/model/model_weights.h"

namespace sgalign::model {
namespace {

namespace fs = std::filesystem;

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

std::vector<fs::path> ShippedModelDirs() {
  std::vector<fs::path> dirs = {fs::current_path() / "models"};
  const fs::path exe_dir = ExecutableDir();
  if (!exe_dir.empty()) {
    dirs.push_back(exe_dir / ".." / ".." / "models");
    dirs.push_back(exe_dir / ".." / "share" / "sgalign" / "models");
  }
  return dirs;
}

std::vector<fs::path> FindShippedModels(const std::vector<fs::path>& dirs) {
  std::vector<fs::path> found;
  for (const fs::path& dir : dirs) {
    for (const std::string_view name :
         {kShippedInvariantModelFile, kShippedWorldModelFile, kShippedGraphModelFile}) {
      std::error_code ec;
      if (!fs::is_regular_file(dir / name, ec)) continue;
      fs::path file = fs::weakly_canonical(dir / name, ec);
      found.push_back(ec ? dir / name : file);
    }
    if (!found.empty()) break;
  }
  return found;
}

StatusOr<fs::path> FindDefaultShippedModel(const std::vector<fs::path>& dirs) {
  std::vector<fs::path> found = FindShippedModels(dirs);
  if (!found.empty()) return found.front();
  std::string searched;
  for (const fs::path& dir : dirs) {
    searched += (searched.empty() ? "" : ", ") + (dir / kShippedInvariantModelFile).string();
  }
  return NotFound("no shipped model: none of {} exists", searched);
}

StatusOr<fs::path> FindModelVocabulary(const fs::path& model_file) {
  SGALIGN_ASSIGN_OR_RETURN(const ModelWeights weights, LoadModelWeights(model_file));
  const fs::path dir = model_file.parent_path();
  const std::string& name = weights.info.vocabulary;
  if (!name.empty()) {
    for (const fs::path& candidate : {dir / name, dir / ".." / "data" / "vocab" / name}) {
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate, ec);
    }
  }
  if (fs::exists(dir / "attributes.txt")) return dir / "attributes.txt";
  return NotFound(
      "model {} names vocabulary \"{}\", found neither next to it nor in ../data/vocab/; give "
      "--vocab",
      model_file.string(), name);
}

}  // namespace sgalign::model

#include "service/server/served_model.h"

#include <unistd.h>

#include <algorithm>
#include <system_error>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "sgalign/model/model_weights.h"
#include "sgalign/model/random_init.h"
#include "sgalign/pipeline/model_set.h"
#include "sgalign/preprocess/attribute_vocabulary.h"

namespace sgalign::service {
namespace {

namespace fs = std::filesystem;

StatusOr<ServedModel> LoadFiles(const fs::path& model_file, const fs::path& vocab_file,
                                PipelineConfig config) {
  config.model_path = model_file.string();
  config.vocabulary_path = vocab_file.string();
  ServedModel served;
  SGALIGN_ASSIGN_OR_RETURN(served.pipeline, CreateAlignmentPipeline(config));
  served.model_path = config.model_path;
  served.vocabulary_path = config.vocabulary_path;
  return served;
}

// A random-init model (seed 0) written to a private scratch directory, loaded, and removed:
// the pipeline keeps everything it needs in memory.
StatusOr<ServedModel> LoadRandomInit(const std::string& vocab_flag, PipelineConfig config) {
  AttributeVocabulary vocabulary;
  if (vocab_flag.empty()) {
    SGALIGN_ASSIGN_OR_RETURN(vocabulary, AttributeVocabulary::FromTerms({{"*", "none"}}));
  } else {
    SGALIGN_ASSIGN_OR_RETURN(vocabulary, AttributeVocabulary::Load(vocab_flag));
  }
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("sgalign-random-init-{}", ::getpid());
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return IoError("cannot create {}: {}", dir.string(), ec.message());
  model::RandomInitOptions init;
  init.seed = 0;
  init.vocab_size = vocabulary.size();
  init.vocabulary = "attributes.txt";
  Status written = vocabulary.Save(dir / "attributes.txt");
  if (written.ok()) written = model::WriteRandomInitModel(dir / "model.safetensors", init);
  if (!written.ok()) {
    fs::remove_all(dir, ec);
    return written;
  }
  StatusOr<ServedModel> served =
      LoadFiles(dir / "model.safetensors", dir / "attributes.txt", std::move(config));
  fs::remove_all(dir, ec);
  if (!served.ok()) return served.status();
  served->random_init = true;
  served->model_path.clear();
  served->vocabulary_path = vocab_flag;
  return served;
}

}  // namespace

std::string ServedModel::Describe() const {
  if (random_init) {
    return fmt::format(
        "RANDOM-INIT model (seed 0, untrained: matches, overlap scores and "
        "transforms are meaningless), vocabulary {}",
        vocabulary_path.empty() ? "of one term" : vocabulary_path);
  }
  const std::string variants = pipeline == nullptr
                                   ? std::string()
                                   : fmt::format("{}", fmt::join(pipeline->model_variants(), ", "));
  if (model_paths.size() > 1) {
    const std::string refinement =
        refinement_model_path.empty()
            ? std::string()
            : fmt::format("; pose search with the similarities of {}", refinement_model_path);
    return fmt::format("models {} (variants {}; default {}{}), vocabulary {}",
                       fmt::join(model_paths, ", "), variants, pipeline->model_variant(),
                       refinement, vocabulary_path);
  }
  return fmt::format("model {} (variant {}), vocabulary {}", model_path, variants, vocabulary_path);
}

std::vector<fs::path> DefaultModelDirs() { return model::ShippedModelDirs(); }

StatusOr<ServedModel> LoadServedModel(const ModelSelection& selection, PipelineConfig config) {
  if (selection.model == kRandomInitModel) return LoadRandomInit(selection.vocab, config);
  std::vector<fs::path> model_files;
  if (selection.model.empty()) {
    model_files = model::FindShippedModels(selection.search_dirs);
    if (model_files.empty()) {
      if (!selection.random_fallback) {
        std::string searched;
        for (const fs::path& dir : selection.search_dirs) {
          searched += (searched.empty() ? "" : ", ") + (dir / kShippedModelFile).string();
        }
        return NotFound("no model: none of {} exists; give --model FILE (or --model {})", searched,
                        kRandomInitModel);
      }
      return LoadRandomInit(selection.vocab, config);
    }
  } else {
    const std::string_view list = selection.model;
    for (std::size_t begin = 0; begin <= list.size();) {
      const std::size_t comma = std::min(list.find(',', begin), list.size());
      const std::string_view item = list.substr(begin, comma - begin);
      if (item.empty()) return InvalidArgument("--model {}: an empty file name", selection.model);
      if (!fs::exists(item)) return NotFound("--model {}: no such file", item);
      model_files.emplace_back(item);
      begin = comma + 1;
    }
  }

  // With a pose-invariant and a world-frame model, the pose search of the invariant one's
  // verified pairs uses the world-frame one's similarities under each pose (AlignOptions::refine,
  // pose_search.h).
  // Both must name one vocabulary.
  std::vector<model::ModelInfo> infos;
  fs::path world_model;
  std::string world_vocabulary;
  int world_vocab_size = 0;
  std::string refinement;  // the default model's refinement model, if any
  for (const fs::path& model_file : model_files) {
    SGALIGN_ASSIGN_OR_RETURN(const model::ModelWeights weights,
                             model::LoadModelWeights(model_file));
    infos.push_back(weights.info);
    if (model::InputFrame(weights.info) == FeatureFrame::kWorld && world_model.empty()) {
      world_model = model_file;
      world_vocabulary = weights.info.vocabulary;
      world_vocab_size = weights.info.vocab_size;
    }
  }
  std::vector<ServedModel> loaded;
  for (std::size_t i = 0; i < model_files.size(); ++i) {
    const fs::path& model_file = model_files[i];
    fs::path vocab_file = selection.vocab;
    if (vocab_file.empty()) {
      SGALIGN_ASSIGN_OR_RETURN(vocab_file, model::FindModelVocabulary(model_file));
    }
    PipelineConfig one_config = config;
    if (model::InputFrame(infos[i]) == FeatureFrame::kInvariant &&
        infos[i].variant != model::kGraphModelVariant && !world_model.empty() &&
        infos[i].vocabulary == world_vocabulary && infos[i].vocab_size == world_vocab_size) {
      one_config.refinement_model_path = world_model.string();
      if (i == 0) refinement = one_config.refinement_model_path;
    }
    SGALIGN_ASSIGN_OR_RETURN(ServedModel one, LoadFiles(model_file, vocab_file, one_config));
    loaded.push_back(std::move(one));
  }
  if (loaded.size() == 1) {
    loaded.front().model_paths = {loaded.front().model_path};
    return std::move(loaded.front());
  }
  ServedModel served;
  served.refinement_model_path = refinement;
  served.model_path = loaded.front().model_path;
  served.vocabulary_path = loaded.front().vocabulary_path;
  std::vector<std::unique_ptr<AlignmentPipeline>> pipelines;
  for (ServedModel& one : loaded) {
    served.model_paths.push_back(one.model_path);
    pipelines.push_back(std::move(one.pipeline));
  }
  SGALIGN_ASSIGN_OR_RETURN(served.pipeline, CreateModelSet(std::move(pipelines), ""));
  return served;
}

}  // namespace sgalign::service

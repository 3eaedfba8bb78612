// Which SGAligner model the in-process workers of `sgalign-server` serve, and the pipeline
// around it.
//
//   --model FILE        that weights file (safetensors); a missing or bad file is an error
//   --model F1,F2,...   several models, one per variant ("sgalign-inv", "sgaligner"): each
//                       request picks one by AlignOptions::model_variant; the first is the
//                       default (sgalign/pipeline/model_set.h)
//   --model random-init a randomly initialised model (seed 0): answers have the right shape
//                       and no meaning; for trying the plumbing only
//   --model ""          (default) the shipped models: in the first search directory
//                       (DefaultModelDirs) that holds any, `sgalign-inv.safetensors` (the
//                       pose-invariant variant, the default) and `sgaligner.safetensors` (the
//                       paper-faithful one, selectable per request); when there is none, the
//                       random-init model, with a warning in the log that says so (or, without
//                       `random_fallback`, as sgalign-worker does: NOT_FOUND)
//   --vocab FILE        the attribute vocabulary (of every model); default: the file each model's
//                       metadata names
//                       ("vocabulary"), next to the model or in data/vocab/ beside the model's
//                       folder (the repository's layout: models/ and data/vocab/), else
//                       `attributes.txt` next to the model.
//                       A random-init model takes its vocabulary size from --vocab when given,
//                       else uses a one-term vocabulary.
//
// Thread-safety: free functions without shared state. Failure: the model's or vocabulary's
// load errors, NOT_FOUND for an explicit --model that does not exist.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "sgalign/core/status.h"
#include "sgalign/model/shipped_models.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign::service {

// The shipped models, the default first (found as sgalign/model/shipped_models.h says, the same
// search as the offline commands').
inline constexpr std::string_view kShippedInvariantModelFile = model::kShippedInvariantModelFile;
inline constexpr std::string_view kShippedModelFile = model::kShippedWorldModelFile;
inline constexpr std::string_view kRandomInitModel = "random-init";

struct ModelSelection {
  std::string model;                               // --model
  std::string vocab;                               // --vocab
  std::vector<std::filesystem::path> search_dirs;  // for the shipped model, in order
  bool random_fallback = true;  // no --model and no shipped model: random-init, else NOT_FOUND
};

struct ServedModel {
  std::unique_ptr<AlignmentPipeline> pipeline;
  bool random_init = false;
  std::string model_path;       // the default model's file; empty for a random-init model
  std::string vocabulary_path;  // its vocabulary; empty for a random-init model's built-in one
  std::vector<std::string> model_paths;  // every model file loaded, the default first
  // The world-frame model the invariant one refines its verified pairs with (AlignOptions::
  // refine); empty when none is served beside it.
  std::string refinement_model_path;
  std::string Describe() const;  // one line for the log
};

// `models/` under the working directory, then the source tree's `models/` as seen from a binary
// in the build tree (<exe>/../../models), then an installed layout (<exe>/../share/sgalign/models).
std::vector<std::filesystem::path> DefaultModelDirs();

// Resolves the selection (above) and loads the pipeline with `config`'s other settings.
StatusOr<ServedModel> LoadServedModel(const ModelSelection& selection, PipelineConfig config);

}  // namespace sgalign::service

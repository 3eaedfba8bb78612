// Where the shipped models and their attribute vocabulary are found: one search for the service
// (sgalign-server, sgalign-worker) and the offline commands (sgalign eval, tune, embed,
// features), so that both use the same files without being told.
//
//   models: in the first of ShippedModelDirs() that holds any of them
//     sgalign-inv.safetensors   the pose-invariant variant: the default
//     sgaligner.safetensors     the paper-faithful (world-frame) variant
//     sgalign-graph.safetensors the graph-only variant (scenes without points)
//   vocabulary: the file the model's metadata names ("vocabulary"), next to the model or in
//     ../data/vocab/ beside the model's folder (the repository's layout: models/ and
//     data/vocab/), else attributes.txt next to the model.
//
// Thread-safety: free functions without shared state (they read the file system).
// Failure: NOT_FOUND naming every place searched; a model's own load errors.
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

#include "sgalign/core/status.h"

namespace sgalign::model {

// The shipped models' file names, the default first.
inline constexpr std::string_view kShippedInvariantModelFile = "sgalign-inv.safetensors";
inline constexpr std::string_view kShippedWorldModelFile = "sgaligner.safetensors";
inline constexpr std::string_view kShippedGraphModelFile = "sgalign-graph.safetensors";

// `models/` under the working directory, then the source tree's `models/` as seen from a binary
// in the build tree (<exe>/../../models), then an installed layout (<exe>/../share/sgalign/models).
std::vector<std::filesystem::path> ShippedModelDirs();

// The shipped models of the first directory of `dirs` that holds any, the default
// (sgalign-inv) first; empty when none holds one.
std::vector<std::filesystem::path> FindShippedModels(
    const std::vector<std::filesystem::path>& dirs = ShippedModelDirs());

// The default shipped model: FindShippedModels(dirs).front(); NOT_FOUND naming the files looked
// for when there is none.
StatusOr<std::filesystem::path> FindDefaultShippedModel(
    const std::vector<std::filesystem::path>& dirs = ShippedModelDirs());

// The vocabulary a model file names (rules above).
StatusOr<std::filesystem::path> FindModelVocabulary(const std::filesystem::path& model_file);

}  // namespace sgalign::model

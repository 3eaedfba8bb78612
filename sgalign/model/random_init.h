// Randomly initialised SGAligner weights, deterministic from a seed: for tests, benchmarks and
// for the service until a trained model ships. The ranges follow PyTorch's defaults for the
// layer types the training code uses, so that activations have realistic magnitudes:
//   nn.Linear / Conv1d(kernel 1): weight and bias ~ U(-1/sqrt(in), 1/sqrt(in))
//   GATConv (PyTorch Geometric):  lin.weight and att_* ~ glorot U(-a, a), a = sqrt(6/(fan_in +
//                                 fan_out)) over the last two dimensions; bias = 0
//   fusion.modality_logits = 1 (method.md section 3)
// The stream of numbers is this project's own (SplitMix64), identical on every platform.
//
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "sgalign/core/status.h"
#include "sgalign/model/model_weights.h"

namespace sgalign::model {

struct RandomInitOptions {
  std::uint64_t seed = 0;
  int vocab_size = 164;    // the reference implementation's attribute vocabulary size
  int num_points = 512;    // recorded in the metadata
  std::string vocabulary;  // vocabulary file name recorded in the metadata (may be empty)
  std::string structure_edges = "relationships";
  std::string structure_root;  // "" (not recorded), kMostRelatedRoot or kCentroidRoot
  // Or kInvariantModelVariant, or kGraphModelVariant (trained modalities S,R,A).
  std::string variant = kModelVariant;
};

ModelWeights RandomInitWeights(const RandomInitOptions& options);

// Writes RandomInitWeights(options) as a model file; INVALID_ARGUMENT for vocab_size < 1 or
// num_points < 1, otherwise the file's write errors.
Status WriteRandomInitModel(const std::filesystem::path& file, const RandomInitOptions& options);

}  // namespace sgalign::model

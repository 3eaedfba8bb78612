// SGAligner inference (method.md section 3, paper-faithful variant "sgaligner"): the model's
// start-here header.
//
//   auto model = SgalignerModel::Load("model.safetensors", ModelOptions{});
//   EmbeddingWorkspace workspace;            // one per thread, reused across scenes
//   SceneEmbeddings embeddings;
//   Status s = (*model)->Embed(scene, origin, Modalities::All(), &workspace, &embeddings);
//
// Object points enter the object encoder as points - origin; the paper's rule is origin = the
// SOURCE scene's centre for both scenes of a pair (method.md section 2, SceneFeatures::centre).
//
// Thread-safety: a loaded SgalignerModel is immutable; one instance may be shared by any number
// of threads calling Embed() at the same time, as long as each thread passes its own
// EmbeddingWorkspace (or uses the overload without one, which makes a temporary workspace per
// call). With ModelOptions::threads > 1, Embed() additionally splits the object encoder over
// that many threads (the calling thread plus threads - 1 it starts and joins before returning).
//
// Failure: Load() reports the first problem with the file (docs/model-format.md). Embed() checks
// the scene against the model before computing anything (shapes, edge indices, finite values,
// modalities the model was trained with) and returns INVALID_ARGUMENT or FAILED_PRECONDITION
// naming the problem; *out is only written when the result is OK.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/status.h"
#include "sgalign/model/encoder_kernels.h"
#include "sgalign/model/layers.h"
#include "sgalign/model/modalities.h"
#include "sgalign/model/model_weights.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign::model {

struct ModelOptions {
  // Threads one Embed() call uses for the object encoder (split over objects); >= 1.
  int threads = 1;
  // Kernel variant; unset = the best one this CPU supports. Forcing one the CPU cannot run is a
  // FAILED_PRECONDITION at Load().
  std::optional<kernels::InstructionSet> instruction_set;
  // Arithmetic of the object encoder's per-point MLP (encoder_kernels.h). kBf16 runs the encoder
  // about 2.3x faster than the FP32 AVX-512 kernels, with per-object cosine of the joint
  // embeddings to FP32 above 0.99998 on the benchmark's sub-scenes (docs/model-speed.md). It needs
  // AVX512-BF16: a CPU without it is a FAILED_PRECONDITION at Load(); it runs on the AVX-512
  // kernels, so instruction_set must be unset or kAvx512 (INVALID_ARGUMENT otherwise). Every
  // other layer of the model stays FP32.
  kernels::Precision precision = kernels::Precision::kFp32;
};

// The output of Embed() for one scene of n objects (row i = SceneFeatures::object_ids[i]).
struct SceneEmbeddings {
  Modalities modalities;  // the enabled ones
  // n x (100 * modalities.count()): blocks weight_k * e_k in P,S,R,A order.
  RowMatrixXf joint;
  // Indexed by Modality: n x 100 L2-normalised e_k; 0 x 0 for a disabled modality.
  std::array<RowMatrixXf, kNumModalities> per_modality;
  // Softmax of the enabled modalities' logits; 0 for a disabled one.
  std::array<float, kNumModalities> weights{};

  const RowMatrixXf& of(Modality m) const { return per_modality[static_cast<int>(m)]; }
};

// Buffers one Embed() call needs. They grow to the largest scene seen and are then reused, so
// steady-state calls do no allocation in the layers. Not thread-safe: one per thread.
class EmbeddingWorkspace {
 public:
  EmbeddingWorkspace() = default;
  // Floats currently held (for tests and monitoring).
  std::size_t capacity_floats() const;

 private:
  friend class SgalignerModel;
  std::vector<float> point_scratch_;  // per worker: kernels::PointMlpScratchFloats(P), aligned
  std::vector<float> pooled_;         // n x 256
  std::vector<float> structure_input_;   // n x 3 (centred structure rows, centroid root)
  std::vector<float> structure_hidden_;  // n x 256 (after GAT1 + ELU)
  std::vector<float> structure_out_;     // n x 256 (after GAT2)
  IncomingEdges graph_;
  GatScratch gat_;
};

class SgalignerModel {
 public:
  static StatusOr<std::unique_ptr<SgalignerModel>> Load(const std::filesystem::path& file,
                                                        const ModelOptions& options = {});
  static StatusOr<std::unique_ptr<SgalignerModel>> FromWeights(ModelWeights weights,
                                                               const ModelOptions& options = {});

  Status Embed(const SceneFeatures& scene, const Eigen::Vector3f& origin, Modalities enabled,
               EmbeddingWorkspace* workspace, SceneEmbeddings* out) const;
  // Same, with a temporary workspace (allocates per call).
  Status Embed(const SceneFeatures& scene, const Eigen::Vector3f& origin, Modalities enabled,
               SceneEmbeddings* out) const;

  const ModelInfo& info() const { return weights_.info; }
  const ModelWeights& weights() const { return weights_; }
  kernels::InstructionSet instruction_set() const { return kernels_->isa; }
  // The object encoder's arithmetic (ModelOptions::precision).
  kernels::Precision precision() const { return kernels_->precision; }
  int threads() const { return threads_; }
  // Joint embedding width for a set of modalities: 100 per modality.
  static int JointDims(Modalities enabled) { return kEmbeddingDims * enabled.count(); }

 private:
  SgalignerModel(ModelWeights weights, const kernels::EncoderKernels* kernels, int threads);

  Status CheckScene(const SceneFeatures& scene, const Eigen::Vector3f& origin,
                    Modalities enabled) const;
  void EncodeObjects(const SceneFeatures& scene, const Eigen::Vector3f& origin,
                     EmbeddingWorkspace* workspace, RowMatrixXf* embedding) const;
  // Requires workspace->graph_ built from the scene's edges.
  void EncodeStructure(const SceneFeatures& scene, EmbeddingWorkspace* workspace,
                       RowMatrixXf* embedding) const;

  ModelWeights weights_;
  RowMatrixXf first_layer_t_;  // object_encoder.mlp.0.weight transposed, [3, 64]
  // kBf16 only: mlp.1 and mlp.2 weights packed for the BF16 encoder (PackBf16Weights), each
  // 64-byte aligned inside this buffer; empty in FP32.
  std::vector<std::uint16_t> bf16_weights_;
  kernels::PointMlpView mlp_view_;
  const kernels::EncoderKernels* kernels_;
  int threads_;
};

}  // namespace sgalign::model

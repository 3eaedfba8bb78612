#include "sgalign/model/sgaligner_model.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <system_error>
#include <thread>
#include <utility>

namespace sgalign::model {
namespace {

constexpr std::size_t kAlignFloats = 16;  // 64 bytes: one cache line, one AVX-512 register

std::size_t RoundUp(std::size_t n, std::size_t multiple) {
  return (n + multiple - 1) / multiple * multiple;
}

void GrowTo(std::vector<float>* buffer, std::size_t size) {
  if (buffer->size() < size) buffer->resize(size);
}

float* AlignedStart(std::vector<float>* buffer) {
  const auto address = reinterpret_cast<std::uintptr_t>(buffer->data());
  const std::size_t misalignment = address % (kAlignFloats * sizeof(float));
  const std::size_t skip = misalignment == 0 ? 0 : (kAlignFloats * sizeof(float) - misalignment) /
                                                       sizeof(float);
  return buffer->data() + skip;
}

// Index of the first row holding a non-finite value, or -1.
template <typename Matrix>
Eigen::Index FirstNonFiniteRow(const Matrix& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    if (!m.row(r).allFinite()) return r;
  }
  return -1;
}

}  // namespace

std::size_t EmbeddingWorkspace::capacity_floats() const {
  return point_scratch_.size() + pooled_.size() + structure_input_.size() +
         structure_hidden_.size() + structure_out_.size() + gat_.projected.size() +
         gat_.alpha_src.size() + gat_.alpha_dst.size() + gat_.coefficients.size();
}

SgalignerModel::SgalignerModel(ModelWeights weights, const kernels::EncoderKernels* kernels,
                               int threads)
    : weights_(std::move(weights)), kernels_(kernels), threads_(threads) {
  first_layer_t_ = weights_.point_mlp[0].weight.transpose();
  mlp_view_.w0_t = first_layer_t_.data();
  mlp_view_.b0 = weights_.point_mlp[0].bias.data();
  mlp_view_.w1 = weights_.point_mlp[1].weight.data();
  mlp_view_.b1 = weights_.point_mlp[1].bias.data();
  mlp_view_.w2 = weights_.point_mlp[2].weight.data();
  mlp_view_.b2 = weights_.point_mlp[2].bias.data();
  if (kernels_->precision == kernels::Precision::kBf16) {
    // Packed once here, not per call: 80 KiB, two 64-byte-aligned blocks (whole cache lines per
    // weight vector) in one buffer.
    constexpr std::size_t kAlignElements = 64 / sizeof(std::uint16_t);
    const std::size_t w1_size =
        RoundUp(kernels::Bf16PackedElements(kernels::kHidden1, kernels::kHidden0), kAlignElements);
    const std::size_t w2_size = kernels::Bf16PackedElements(kernels::kHidden2, kernels::kHidden1);
    bf16_weights_.resize(w1_size + w2_size + kAlignElements);
    const auto address = reinterpret_cast<std::uintptr_t>(bf16_weights_.data());
    const std::size_t skip = (64 - address % 64) % 64 / sizeof(std::uint16_t);
    std::uint16_t* w1 = bf16_weights_.data() + skip;
    std::uint16_t* w2 = w1 + w1_size;
    kernels::PackBf16Weights(mlp_view_.w1, kernels::kHidden1, kernels::kHidden0, w1);
    kernels::PackBf16Weights(mlp_view_.w2, kernels::kHidden2, kernels::kHidden1, w2);
    mlp_view_.w1_bf16 = w1;
    mlp_view_.w2_bf16 = w2;
  }
}

StatusOr<std::unique_ptr<SgalignerModel>> SgalignerModel::Load(const std::filesystem::path& file,
                                                               const ModelOptions& options) {
  SGALIGN_ASSIGN_OR_RETURN(ModelWeights weights, LoadModelWeights(file));
  return FromWeights(std::move(weights), options);
}

StatusOr<std::unique_ptr<SgalignerModel>> SgalignerModel::FromWeights(
    ModelWeights weights, const ModelOptions& options) {
  if (options.threads < 1) {
    return InvalidArgument("model options: threads must be at least 1, got {}", options.threads);
  }
  kernels::InstructionSet isa = options.instruction_set.value_or(kernels::BestInstructionSet());
  if (options.precision == kernels::Precision::kBf16) {
    // The BF16 encoder is AVX-512 code and the rest of its model runs on the AVX-512 kernels.
    if (options.instruction_set.has_value() && isa != kernels::InstructionSet::kAvx512) {
      return InvalidArgument(
          "model options: the bf16 object encoder runs on the avx512 kernels, not on the {} "
          "ones (leave instruction_set unset or set it to avx512)",
          kernels::InstructionSetName(isa));
    }
    if (!kernels::CpuSupports(kernels::Precision::kBf16)) {
      return FailedPrecondition(
          "model options: this CPU cannot run the bf16 object encoder (it needs AVX512-BF16)");
    }
    isa = kernels::InstructionSet::kAvx512;
  }
  if (!kernels::CpuSupports(isa)) {
    return FailedPrecondition("model options: this CPU cannot run the {} kernels",
                              kernels::InstructionSetName(isa));
  }
  return std::unique_ptr<SgalignerModel>(new SgalignerModel(
      std::move(weights), &kernels::KernelsFor(isa, options.precision), options.threads));
}

Status SgalignerModel::CheckScene(const SceneFeatures& scene, const Eigen::Vector3f& origin,
                                  Modalities enabled) const {
  if (enabled.empty()) return InvalidArgument("no modality enabled");
  if (scene.frame != InputFrame(info())) {
    return FailedPrecondition(
        "the scene's features are in the {} frame, but model variant {} reads the {} frame",
        FeatureFrameName(scene.frame), info().variant, FeatureFrameName(InputFrame(info())));
  }
  if (!enabled.IsSubsetOf(info().trained)) {
    return FailedPrecondition("modalities {} requested, but the model was trained with {} only",
                              enabled.ToString(), info().trained.ToString());
  }
  const Eigen::Index n = scene.num_objects();
  if (enabled.Has(Modality::kObject)) {
    if (scene.num_points < 1) {
      return InvalidArgument("num_points is {}, expected at least 1", scene.num_points);
    }
    if (info().num_points > 0 && scene.num_points != info().num_points) {
      return InvalidArgument("objects have {} points, the model was trained with {}",
                             scene.num_points, info().num_points);
    }
    if (scene.points.rows() != n * scene.num_points) {
      return InvalidArgument("points has {} rows, expected {} objects x {} points = {}",
                             scene.points.rows(), n, scene.num_points, n * scene.num_points);
    }
    if (!origin.allFinite()) return InvalidArgument("the origin is not finite");
    if (const Eigen::Index row = FirstNonFiniteRow(scene.points); row >= 0) {
      return InvalidArgument("object row {} has a non-finite point", row / scene.num_points);
    }
  }
  if (enabled.Has(Modality::kStructure)) {
    if (scene.structure.rows() != n) {
      return InvalidArgument("structure has {} rows for {} objects", scene.structure.rows(), n);
    }
    if (const Eigen::Index row = FirstNonFiniteRow(scene.structure); row >= 0) {
      return InvalidArgument("structure row {} is not finite", row);
    }
    for (std::size_t e = 0; e < scene.edges.size(); ++e) {
      const auto [source, target] = scene.edges[e];
      if (source < 0 || source >= n || target < 0 || target >= n) {
        return InvalidArgument("edge {} ({} -> {}) refers to a row outside [0, {})", e, source,
                               target, n);
      }
    }
  }
  if (enabled.Has(Modality::kRelationship)) {
    if (scene.relationships.rows() != n || scene.relationships.cols() != kRelationshipDims) {
      return InvalidArgument("relationships is {} x {}, expected {} x {}",
                             scene.relationships.rows(), scene.relationships.cols(), n,
                             kRelationshipDims);
    }
    if (const Eigen::Index row = FirstNonFiniteRow(scene.relationships); row >= 0) {
      return InvalidArgument("relationships row {} is not finite", row);
    }
  }
  if (enabled.Has(Modality::kAttribute)) {
    if (scene.attributes.rows() != n || scene.attributes.cols() != info().vocab_size) {
      return InvalidArgument("attributes is {} x {}, expected {} x {} (the model's vocabulary)",
                             scene.attributes.rows(), scene.attributes.cols(), n,
                             info().vocab_size);
    }
    if (const Eigen::Index row = FirstNonFiniteRow(scene.attributes); row >= 0) {
      return InvalidArgument("attributes row {} is not finite", row);
    }
  }
  return Status::Ok();
}

void SgalignerModel::EncodeObjects(const SceneFeatures& scene, const Eigen::Vector3f& origin,
                                   EmbeddingWorkspace* workspace, RowMatrixXf* embedding) const {
  const int n = scene.num_objects();
  const int num_points = scene.num_points;
  const int workers = std::max(1, std::min(threads_, n));
  const std::size_t per_worker = RoundUp(kernels::PointMlpScratchFloats(num_points), kAlignFloats);
  GrowTo(&workspace->point_scratch_, per_worker * static_cast<std::size_t>(workers) + kAlignFloats);
  GrowTo(&workspace->pooled_, static_cast<std::size_t>(n) * kPointFeatureDims);
  float* scratch = AlignedStart(&workspace->point_scratch_);
  float* pooled = workspace->pooled_.data();
  const float* points = scene.points.data();
  const float origin_xyz[3] = {origin.x(), origin.y(), origin.z()};

  // Worker w encodes the contiguous object range [n w / workers, n (w + 1) / workers).
  auto encode_range = [&](int w) {
    const int begin = static_cast<int>(static_cast<std::int64_t>(n) * w / workers);
    const int end = static_cast<int>(static_cast<std::int64_t>(n) * (w + 1) / workers);
    if (end <= begin) return;
    kernels_->pool_object_features(
        mlp_view_, points + static_cast<std::ptrdiff_t>(begin) * num_points * 3, end - begin,
        num_points, origin_xyz, pooled + static_cast<std::ptrdiff_t>(begin) * kPointFeatureDims,
        scratch + per_worker * static_cast<std::size_t>(w));
  };
  if (workers == 1) {
    encode_range(0);
  } else {
    std::vector<std::thread> started;
    started.reserve(static_cast<std::size_t>(workers) - 1);
    int next = 1;
    try {
      for (; next < workers; ++next) started.emplace_back(encode_range, next);
    } catch (const std::system_error&) {
      // No thread could be started: the remaining ranges run on this thread below.
    }
    encode_range(0);
    for (int w = next; w < workers; ++w) encode_range(w);
    for (std::thread& t : started) t.join();
  }

  embedding->resize(n, kEmbeddingDims);
  ApplyLinear(weights_.object_head, Eigen::Map<const RowMatrixXf>(pooled, n, kPointFeatureDims),
              *embedding, kernels_->gemm_abt);
}

void SgalignerModel::EncodeStructure(const SceneFeatures& scene, EmbeddingWorkspace* workspace,
                                     RowMatrixXf* embedding) const {
  const int n = scene.num_objects();
  GrowTo(&workspace->structure_hidden_, static_cast<std::size_t>(n) * kGatDims);
  GrowTo(&workspace->structure_out_, static_cast<std::size_t>(n) * kGatDims);
  Eigen::Map<RowMatrixXf> hidden(workspace->structure_hidden_.data(), n, kGatDims);
  Eigen::Map<RowMatrixXf> out(workspace->structure_out_.data(), n, kGatDims);
  // S(x) = head(GAT2(ELU(GAT1(x)))), no activation after GAT2 (docs/model-format.md).
  if (weights_.info.structure_root == kCentroidRoot) {
    GrowTo(&workspace->structure_input_, static_cast<std::size_t>(n) * kStructureInputDims);
    Eigen::Map<RowMatrixXf> input(workspace->structure_input_.data(), n, kStructureInputDims);
    input = scene.structure;
    if (n > 0) {
      const Eigen::RowVectorXf mean = input.colwise().mean();
      input.rowwise() -= mean;
    }
    ApplyGat(weights_.gat1, workspace->graph_, input, &workspace->gat_, hidden, kernels_->gemm_abt);
  } else {
    ApplyGat(weights_.gat1, workspace->graph_, scene.structure, &workspace->gat_, hidden,
             kernels_->gemm_abt);
  }
  ApplyElu(hidden);
  ApplyGat(weights_.gat2, workspace->graph_, hidden, &workspace->gat_, out, kernels_->gemm_abt);
  embedding->resize(n, kEmbeddingDims);
  ApplyLinear(weights_.structure_head, out, *embedding, kernels_->gemm_abt);
}

Status SgalignerModel::Embed(const SceneFeatures& scene, const Eigen::Vector3f& origin,
                             Modalities enabled, EmbeddingWorkspace* workspace,
                             SceneEmbeddings* out) const {
  if (Status s = CheckScene(scene, origin, enabled); !s.ok()) {
    return s.WithContext("scene '" + scene.scene_id + "'");
  }
  const int n = scene.num_objects();
  if (enabled.Has(Modality::kStructure)) {
    // The last step that can fail (edge indices were checked above); nothing is written to *out
    // before it.
    if (Status s = BuildIncomingEdges(n, scene.edges, &workspace->graph_); !s.ok()) {
      return s.WithContext("scene '" + scene.scene_id + "'");
    }
  }
  for (const Modality m : kModalityOrder) {
    if (!enabled.Has(m)) out->per_modality[static_cast<int>(m)].resize(0, 0);
  }
  if (enabled.Has(Modality::kObject)) {
    EncodeObjects(scene, origin, workspace, &out->per_modality[static_cast<int>(Modality::kObject)]);
  }
  if (enabled.Has(Modality::kStructure)) {
    EncodeStructure(scene, workspace, &out->per_modality[static_cast<int>(Modality::kStructure)]);
  }
  if (enabled.Has(Modality::kRelationship)) {
    RowMatrixXf& r = out->per_modality[static_cast<int>(Modality::kRelationship)];
    r.resize(n, kEmbeddingDims);
    ApplyLinear(weights_.relationship, scene.relationships, r, kernels_->gemm_abt);
  }
  if (enabled.Has(Modality::kAttribute)) {
    RowMatrixXf& a = out->per_modality[static_cast<int>(Modality::kAttribute)];
    a.resize(n, kEmbeddingDims);
    ApplyLinear(weights_.attribute, scene.attributes, a, kernels_->gemm_abt);
  }

  std::array<const RowMatrixXf*, kNumModalities> normalised{};
  for (const Modality m : kModalityOrder) {
    if (!enabled.Has(m)) continue;
    RowMatrixXf& e = out->per_modality[static_cast<int>(m)];
    NormaliseRows(e);
    normalised[static_cast<int>(m)] = &e;
  }
  out->modalities = enabled;
  out->weights = ModalityWeights(weights_.modality_logits, enabled);
  out->joint.resize(n, JointDims(enabled));
  ConcatenateJoint(normalised, out->weights, enabled, out->joint);
  return Status::Ok();
}

Status SgalignerModel::Embed(const SceneFeatures& scene, const Eigen::Vector3f& origin,
                             Modalities enabled, SceneEmbeddings* out) const {
  EmbeddingWorkspace workspace;
  return Embed(scene, origin, enabled, &workspace, out);
}

}  // namespace sgalign::model

#include "sgalign/model/random_init.h"

#include <cmath>

#include <fmt/format.h>

namespace sgalign::model {
namespace {

// SplitMix64: a small, well-mixed generator whose output is fixed by its definition.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [-bound, bound).
  float Uniform(float bound) {
    const double unit = static_cast<double>(Next() >> 11) * 0x1.0p-53;  // [0, 1)
    return static_cast<float>((2.0 * unit - 1.0) * bound);
  }

 private:
  std::uint64_t state_;
};

template <typename Matrix>
void FillUniform(SplitMix64& rng, float bound, Matrix& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.Uniform(bound);
}

void InitLinear(SplitMix64& rng, LinearWeights& layer) {
  const float bound = 1.0F / std::sqrt(static_cast<float>(layer.weight.cols()));
  FillUniform(rng, bound, layer.weight);
  FillUniform(rng, bound, layer.bias);
}

float GlorotBound(Eigen::Index fan_in, Eigen::Index fan_out) {
  return std::sqrt(6.0F / static_cast<float>(fan_in + fan_out));
}

void InitGat(SplitMix64& rng, GatWeights& layer) {
  FillUniform(rng, GlorotBound(layer.lin.cols(), layer.lin.rows()), layer.lin);
  // PyG stores att_* as [1, heads, 128]; glorot uses its last two dimensions.
  FillUniform(rng, GlorotBound(kGatHeads, kGatHeadDims), layer.att_src);
  FillUniform(rng, GlorotBound(kGatHeads, kGatHeadDims), layer.att_dst);
  layer.bias.setZero();
}

}  // namespace

ModelWeights RandomInitWeights(const RandomInitOptions& options) {
  ModelWeights w = ModelWeights::Zeros(options.vocab_size);
  SplitMix64 rng(options.seed);
  for (LinearWeights& layer : w.point_mlp) InitLinear(rng, layer);
  InitLinear(rng, w.object_head);
  InitGat(rng, w.gat1);
  InitGat(rng, w.gat2);
  InitLinear(rng, w.structure_head);
  InitLinear(rng, w.relationship);
  InitLinear(rng, w.attribute);
  w.modality_logits.setOnes();
  w.info.num_points = options.num_points;
  w.info.vocabulary = options.vocabulary;
  w.info.structure_edges = options.structure_edges;
  w.info.structure_root = options.structure_root;
  w.info.variant = options.variant;
  if (options.variant == kGraphModelVariant) {  // no object encoder: scenes without points
    w.info.trained = Modalities::Of(Modality::kStructure)
                         .With(Modality::kRelationship)
                         .With(Modality::kAttribute);
  }
  w.info.training = fmt::format(R"({{"init": "random", "seed": {}}})", options.seed);
  return w;
}

Status WriteRandomInitModel(const std::filesystem::path& file, const RandomInitOptions& options) {
  if (options.vocab_size < 1) {
    return InvalidArgument("random init: vocab_size must be at least 1, got {}",
                           options.vocab_size);
  }
  if (options.variant != kModelVariant && options.variant != kInvariantModelVariant &&
      options.variant != kGraphModelVariant) {
    return InvalidArgument("random init: unknown variant '{}'", options.variant);
  }
  if (options.num_points < 1) {
    return InvalidArgument("random init: num_points must be at least 1, got {}",
                           options.num_points);
  }
  return SaveModelWeights(file, RandomInitWeights(options));
}

}  // namespace sgalign::model

#include "sgalign/model/model_weights.h"

#include <charconv>
#include <cmath>
#include <set>
#include <type_traits>
#include <utility>
#include <vector>

#include "sgalign/model/encoder_kernels.h"
#include "sgalign/preprocess/structure_graph.h"

namespace sgalign::model {
namespace {

// One tensor of the architecture: its contract name, shape and where its values live.
template <typename Float>
struct TensorSlot {
  std::string name;
  std::vector<std::int64_t> shape;
  Float* data;
};

template <typename Weights>
auto Slots(Weights& w) {
  using Float = std::conditional_t<std::is_const_v<Weights>, const float, float>;
  std::vector<TensorSlot<Float>> slots;
  auto matrix = [&](std::string name, auto& m) {
    slots.push_back({std::move(name), {m.rows(), m.cols()}, m.data()});
  };
  auto vector = [&](std::string name, auto& v) {
    slots.push_back({std::move(name), {v.size()}, v.data()});
  };
  auto linear = [&](const std::string& prefix, auto& layer) {
    matrix(prefix + ".weight", layer.weight);
    vector(prefix + ".bias", layer.bias);
  };
  auto gat = [&](const std::string& prefix, auto& layer) {
    matrix(prefix + ".lin.weight", layer.lin);
    matrix(prefix + ".att_src", layer.att_src);
    matrix(prefix + ".att_dst", layer.att_dst);
    vector(prefix + ".bias", layer.bias);
  };
  for (int i = 0; i < 3; ++i) linear("object_encoder.mlp." + std::to_string(i), w.point_mlp[i]);
  linear("object_encoder.head", w.object_head);
  gat("structure_encoder.gat1", w.gat1);
  gat("structure_encoder.gat2", w.gat2);
  linear("structure_encoder.head", w.structure_head);
  linear("relationship_encoder", w.relationship);
  linear("attribute_encoder", w.attribute);
  vector("fusion.modality_logits", w.modality_logits);
  return slots;
}

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string text = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += ", ";
    text += std::to_string(shape[i]);
  }
  return text + "]";
}

StatusOr<int> ParsePositiveInt(const std::string& key, const std::string& text) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value <= 0) {
    return InvalidArgument("metadata \"{}\" = \"{}\" is not a positive integer", key, text);
  }
  return value;
}

// The metadata checks of docs/model-format.md. vocab_size comes from the tensor shapes.
StatusOr<ModelInfo> ParseInfo(const std::map<std::string, std::string>& metadata, int vocab_size) {
  auto get = [&](const std::string& key) -> const std::string* {
    const auto it = metadata.find(key);
    return it == metadata.end() ? nullptr : &it->second;
  };
  const std::string* format = get("format");
  if (format == nullptr || *format != kModelFormat) {
    return InvalidArgument("not an {} file: metadata \"format\" is {}", kModelFormat,
                           format == nullptr ? "missing" : "\"" + *format + "\"");
  }
  const std::string* version = get("format_version");
  if (version == nullptr || *version != kModelFormatVersion) {
    return Unimplemented("metadata \"format_version\" is {}; this build reads version {}",
                         version == nullptr ? "missing" : "\"" + *version + "\"",
                         kModelFormatVersion);
  }
  ModelInfo info;
  info.metadata = metadata;
  info.vocab_size = vocab_size;
  const std::string* variant = get("variant");
  if (variant == nullptr || (*variant != kModelVariant && *variant != kInvariantModelVariant &&
                             *variant != kGraphModelVariant)) {
    return Unimplemented("metadata \"variant\" is {}; this build runs \"{}\", \"{}\" and \"{}\"",
                         variant == nullptr ? "missing" : "\"" + *variant + "\"", kModelVariant,
                         kInvariantModelVariant, kGraphModelVariant);
  }
  info.variant = *variant;
  if (const std::string* m = get("modalities")) {
    StatusOr<Modalities> trained = Modalities::Parse(*m);
    if (!trained.ok()) return trained.status().WithContext("metadata \"modalities\"");
    info.trained = *trained;
  }
  if (const std::string* p = get("num_points")) {
    SGALIGN_ASSIGN_OR_RETURN(info.num_points, ParsePositiveInt("num_points", *p));
  }
  if (const std::string* v = get("vocab_size")) {
    SGALIGN_ASSIGN_OR_RETURN(const int declared, ParsePositiveInt("vocab_size", *v));
    if (declared != vocab_size) {
      return InvalidArgument(
          "metadata \"vocab_size\" = {} disagrees with attribute_encoder.weight [{}, {}]", declared,
          kEmbeddingDims, vocab_size);
    }
  }
  if (const std::string* e = get("structure_edges")) {
    if (*e != "relationships" && *e != "complete") {
      return InvalidArgument(
          "metadata \"structure_edges\" = \"{}\" is neither \"relationships\" nor \"complete\"",
          *e);
    }
    info.structure_edges = *e;
  }
  if (const std::string* r = get("structure_root")) {
    if (*r != kMostRelatedRoot && *r != kCentroidRoot) {
      return InvalidArgument("metadata \"structure_root\" = \"{}\" is neither \"{}\" nor \"{}\"",
                             *r, kMostRelatedRoot, kCentroidRoot);
    }
    info.structure_root = *r;
  }
  if (const std::string* v = get("vocabulary")) info.vocabulary = *v;
  if (const std::string* t = get("training")) info.training = *t;
  return info;
}

}  // namespace

ModelWeights ModelWeights::Zeros(int vocab_size) {
  ModelWeights w;
  auto linear = [](LinearWeights& l, int out, int in) {
    l.weight = RowMatrixXf::Zero(out, in);
    l.bias = Eigen::RowVectorXf::Zero(out);
  };
  auto gat = [](GatWeights& g, int in) {
    g.lin = RowMatrixXf::Zero(kGatDims, in);
    g.att_src = RowMatrixXf::Zero(kGatHeads, kGatHeadDims);
    g.att_dst = RowMatrixXf::Zero(kGatHeads, kGatHeadDims);
    g.bias = Eigen::RowVectorXf::Zero(kGatDims);
  };
  linear(w.point_mlp[0], kernels::kHidden0, kernels::kPointDims);
  linear(w.point_mlp[1], kernels::kHidden1, kernels::kHidden0);
  linear(w.point_mlp[2], kernels::kHidden2, kernels::kHidden1);
  linear(w.object_head, kEmbeddingDims, kPointFeatureDims);
  gat(w.gat1, kStructureInputDims);
  gat(w.gat2, kGatDims);
  linear(w.structure_head, kEmbeddingDims, kGatDims);
  linear(w.relationship, kEmbeddingDims, kRelationshipDims);
  linear(w.attribute, kEmbeddingDims, vocab_size);
  w.modality_logits = Eigen::Vector4f::Ones();
  w.info.vocab_size = vocab_size;
  w.info.metadata = {{"format", kModelFormat},
                     {"format_version", kModelFormatVersion},
                     {"variant", kModelVariant},
                     {"modalities", Modalities::All().ToString()},
                     {"vocab_size", std::to_string(vocab_size)}};
  return w;
}

StatusOr<ModelWeights> ModelWeights::FromSafetensors(const SafetensorsFile& file) {
  const auto attribute = file.tensors.find("attribute_encoder.weight");
  if (attribute == file.tensors.end()) {
    return InvalidArgument(
        "missing tensor 'attribute_encoder.weight' (it fixes the vocabulary "
        "size)");
  }
  const std::vector<std::int64_t>& attribute_shape = attribute->second.shape;
  if (attribute_shape.size() != 2 || attribute_shape[0] != kEmbeddingDims ||
      attribute_shape[1] < 1 || attribute_shape[1] > 1'000'000) {
    return InvalidArgument(
        "tensor 'attribute_encoder.weight' has shape {}, expected [{}, V] "
        "with V the attribute vocabulary size",
        ShapeText(attribute_shape), kEmbeddingDims);
  }
  const int vocab_size = static_cast<int>(attribute_shape[1]);
  SGALIGN_ASSIGN_OR_RETURN(ModelInfo info, ParseInfo(file.metadata, vocab_size));

  ModelWeights w = Zeros(vocab_size);
  w.info = std::move(info);
  std::set<std::string> expected;
  std::string missing;
  for (const TensorSlot<float>& slot : Slots(w)) {
    expected.insert(slot.name);
    const auto it = file.tensors.find(slot.name);
    if (it == file.tensors.end()) {
      missing += (missing.empty() ? "'" : ", '") + slot.name + "'";
      continue;
    }
    const FloatTensor& tensor = it->second;
    if (tensor.shape != slot.shape) {
      return InvalidArgument("tensor '{}' has shape {}, expected {}", slot.name,
                             ShapeText(tensor.shape), ShapeText(slot.shape));
    }
    for (std::size_t i = 0; i < tensor.values.size(); ++i) {
      if (!std::isfinite(tensor.values[i])) {
        return InvalidArgument("tensor '{}' holds a non-finite value at flat index {}", slot.name,
                               i);
      }
      slot.data[i] = tensor.values[i];
    }
  }
  if (!missing.empty()) return InvalidArgument("missing tensor(s) {}", missing);
  for (const auto& [name, tensor] : file.tensors) {
    if (expected.count(name) == 0) {
      return InvalidArgument(
          "unexpected tensor '{}' (shape {}) is not part of the {} "
          "architecture",
          name, ShapeText(tensor.shape), kModelVariant);
    }
  }
  return w;
}

SafetensorsFile ModelWeights::ToSafetensors() const {
  SafetensorsFile file;
  for (const TensorSlot<const float>& slot : Slots(*this)) {
    FloatTensor tensor;
    tensor.shape = slot.shape;
    tensor.values.assign(slot.data, slot.data + tensor.num_elements());
    file.tensors.emplace(slot.name, std::move(tensor));
  }
  file.metadata = info.metadata;
  file.metadata["format"] = kModelFormat;
  file.metadata["format_version"] = kModelFormatVersion;
  file.metadata["variant"] = info.variant;
  file.metadata["vocab_size"] = std::to_string(info.vocab_size);
  file.metadata["modalities"] = info.trained.ToString();
  if (info.num_points > 0) file.metadata["num_points"] = std::to_string(info.num_points);
  if (!info.vocabulary.empty()) file.metadata["vocabulary"] = info.vocabulary;
  if (!info.structure_edges.empty()) file.metadata["structure_edges"] = info.structure_edges;
  if (!info.structure_root.empty()) file.metadata["structure_root"] = info.structure_root;
  if (!info.training.empty()) file.metadata["training"] = info.training;
  return file;
}

FeatureFrame InputFrame(const ModelInfo& info) {
  return info.variant == kInvariantModelVariant || info.variant == kGraphModelVariant
             ? FeatureFrame::kInvariant
             : FeatureFrame::kWorld;
}

FeatureOptions ModelFeatureOptions(const ModelInfo& info) {
  FeatureOptions options;
  options.frame = InputFrame(info);
  if (info.num_points > 0) options.num_points = info.num_points;
  if (auto edges = ParseStructureEdges(info.structure_edges)) options.structure_edges = *edges;
  options.graph_only = info.variant == kGraphModelVariant;
  return options;
}

StatusOr<ModelWeights> LoadModelWeights(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(const SafetensorsFile contents, ReadSafetensors(file));
  StatusOr<ModelWeights> weights = ModelWeights::FromSafetensors(contents);
  if (!weights.ok()) return weights.status().WithContext(file.string());
  return weights;
}

Status SaveModelWeights(const std::filesystem::path& file, const ModelWeights& weights) {
  return WriteSafetensors(file, weights.ToSafetensors());
}

}  // namespace sgalign::model

// The weights of the paper-faithful SGAligner model ("sgaligner", method.md section 3) and the
// checks that tie a weights file to that architecture (docs/model-format.md).
//
// FromSafetensors() accepts a file only when every tensor the architecture needs is present with
// exactly its shape, there is no other tensor, every value is finite and the metadata describes
// this format; otherwise it returns the first problem (every missing tensor named at once), and
// nothing is half-loaded. The attribute vocabulary size V is read from
// attribute_encoder.weight's shape and must agree with metadata "vocab_size" when that is given.
//
// Thread-safety: a value type; a const ModelWeights may be read from any number of threads.
#pragma once

#include <map>
#include <string>

#include <Eigen/Core>

#include "sgalign/core/status.h"
#include "sgalign/model/modalities.h"
#include "sgalign/model/safetensors.h"
#include "sgalign/preprocess/invariant_frame.h"
#include "sgalign/preprocess/scene_features.h"
#include "sgalign/preprocess/scene_features_builder.h"

namespace sgalign::model {

// Architecture constants of the "sgaligner" variant.
inline constexpr int kEmbeddingDims = 100;     // every modality's output
inline constexpr int kPointFeatureDims = 256;  // PointNet after max-pool
inline constexpr int kStructureInputDims = 3;  // c_root - c_i
inline constexpr int kGatHeads = 2;
inline constexpr int kGatHeadDims = 128;
inline constexpr int kGatDims = kGatHeads * kGatHeadDims;  // heads concatenated
inline constexpr int kRelationshipDims = 41;               // 3DSSG predicates incl. "none"
inline constexpr float kGatNegativeSlope = 0.2F;

inline constexpr const char* kModelFormat = "sgalign-model";
inline constexpr const char* kModelFormatVersion = "1";
inline constexpr const char* kModelVariant = "sgaligner";  // paper-faithful, world frame
// The same architecture on pose-invariant inputs (method.md section 6, invariant_frame.h).
inline constexpr const char* kInvariantModelVariant = "sgalign-inv";
// The graph-only variant (graph_features.h): structure, relationships and attributes on the
// invariant frame's structure features from object positions, for scenes without points.
inline constexpr const char* kGraphModelVariant = "sgalign-graph";

// Metadata "structure_root": the root r of the structure feature c_r - c_i that S sees.
// kMostRelatedRoot (also when the file does not say): the exported rows as they are (root = the
// object in the most relationships, method.md section 2). kCentroidRoot: the rows minus their
// mean over the scene, i.e. r = the mean of the scene's barycentres.
inline constexpr const char* kMostRelatedRoot = "most-related";
inline constexpr const char* kCentroidRoot = "centroid";

// A Linear layer as PyTorch stores it: y = x W^T + b, W [out, in].
struct LinearWeights {
  RowMatrixXf weight;
  Eigen::RowVectorXf bias;
};

// One GATConv layer (PyTorch Geometric semantics): lin [heads*128, in] without bias,
// att_src/att_dst [heads, 128], bias [heads*128].
struct GatWeights {
  RowMatrixXf lin;
  RowMatrixXf att_src;
  RowMatrixXf att_dst;
  Eigen::RowVectorXf bias;
};

// What the file's "__metadata__" says about the model.
struct ModelInfo {
  std::string variant =
      kModelVariant;  // "variant": kModelVariant, kInvariantModelVariant, kGraph..
  Modalities trained = Modalities::All();  // "modalities"
  int num_points = 0;                      // "num_points"; 0 when the file does not say
  int vocab_size = 0;                      // V
  std::string vocabulary;                  // "vocabulary": the vocabulary file's name
  std::string structure_edges;             // "relationships" | "complete" | "" (not recorded)
  std::string structure_root;              // kMostRelatedRoot | kCentroidRoot | "" (not recorded)
  std::string training;                    // "training": JSON text, opaque here
  std::map<std::string, std::string> metadata;  // everything, verbatim
};

struct ModelWeights {
  ModelInfo info;
  LinearWeights point_mlp[3];    // object_encoder.mlp.{0,1,2}: 3 -> 64 -> 128 -> 256
  LinearWeights object_head;     // object_encoder.head: 256 -> 100
  GatWeights gat1;               // structure_encoder.gat1: 3 -> 2 x 128
  GatWeights gat2;               // structure_encoder.gat2: 256 -> 2 x 128
  LinearWeights structure_head;  // structure_encoder.head: 256 -> 100
  LinearWeights relationship;    // relationship_encoder: 41 -> 100
  LinearWeights attribute;       // attribute_encoder: V -> 100
  Eigen::Vector4f modality_logits = Eigen::Vector4f::Ones();  // fusion.modality_logits, P,S,R,A

  // Zero-filled weights of the right shapes for vocabulary size V, metadata filled in.
  static ModelWeights Zeros(int vocab_size);

  static StatusOr<ModelWeights> FromSafetensors(const SafetensorsFile& file);
  // The file form: every tensor under its contract name, info.metadata plus the format keys.
  SafetensorsFile ToSafetensors() const;
};

// The frame of the inputs a variant was trained on: kInvariant for kInvariantModelVariant and
// kGraphModelVariant.
FeatureFrame InputFrame(const ModelInfo& info);
// The pre-processing the model's metadata asks for: its frame, points per object and structure
// edges (library defaults where the file records none; Load() has already checked the names).
FeatureOptions ModelFeatureOptions(const ModelInfo& info);

// Reads and checks a weights file; errors start with the file's path.
StatusOr<ModelWeights> LoadModelWeights(const std::filesystem::path& file);
Status SaveModelWeights(const std::filesystem::path& file, const ModelWeights& weights);

}  // namespace sgalign::model

// BF16 against FP32 on real inputs (docs/model-speed.md, "BF16 object encoder"): every sub-scene
// of a benchmark split, pre-processed as the model's metadata asks (ModelFeatureOptions, as the
// pipeline does), embedded by the same weights loaded twice, with ModelOptions::precision kFp32
// and kBf16, each scene relative to its own centre, all the modalities the model was trained
// with. Prints the per-object cosine of the joint embeddings and of the object embeddings P
// (min, 1st percentile, mean) and the CPU time of each precision's Embed() calls.
//
//   model_embedding_parity DATASET SPLIT MODEL VOCAB
//   e.g. model_embedding_parity out/small test models/sgalign-inv.safetensors
//                               data/vocab/attributes-v1.txt
//
// Only embeddings are compared: no matching, no metric of the split is computed, so this may run
// on the test split. Exit status 1 on any error, 2 on bad arguments, 3 if BF16 cannot run here.
#include <fmt/format.h>

#include <algorithm>
#include <ctime>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/model/sgaligner_model.h"
#include "sgalign/preprocess/attribute_vocabulary.h"
#include "sgalign/preprocess/scene_features_builder.h"

namespace sgalign::model {
namespace {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Cosine of row r of a and of b.
double RowCosine(const RowMatrixXf& a, const RowMatrixXf& b, Eigen::Index r) {
  const double dot = a.row(r).cast<double>().dot(b.row(r).cast<double>());
  const double norms = a.row(r).cast<double>().norm() * b.row(r).cast<double>().norm();
  return norms > 0.0 ? dot / norms : 1.0;  // two zero rows agree
}

void PrintCosines(const char* what, std::vector<double> cosines) {
  if (cosines.empty()) return;
  std::sort(cosines.begin(), cosines.end());
  double sum = 0.0;
  for (const double c : cosines) sum += c;
  const std::size_t p1 = cosines.size() / 100;  // the 1st percentile, rounded down
  std::cout << fmt::format(
      "{:<28} objects {:6}  min {:.6f}  1st percentile {:.6f}  mean {:.7f}  "
      "1 - mean {:.2e}\n",
      what, cosines.size(), cosines.front(), cosines[p1], sum / static_cast<double>(cosines.size()),
      1.0 - sum / static_cast<double>(cosines.size()));
}

Status Run(const std::string& dataset, const std::string& split, const std::string& model_path,
           const std::string& vocab_path) {
  ModelOptions fp32_options;
  ModelOptions bf16_options;
  bf16_options.precision = kernels::Precision::kBf16;
  SGALIGN_ASSIGN_OR_RETURN(const auto fp32, SgalignerModel::Load(model_path, fp32_options));
  SGALIGN_ASSIGN_OR_RETURN(const auto bf16, SgalignerModel::Load(model_path, bf16_options));
  SGALIGN_ASSIGN_OR_RETURN(const AttributeVocabulary vocabulary,
                           AttributeVocabulary::Load(vocab_path));
  const ModelInfo& info = fp32->info();
  if (vocabulary.size() != info.vocab_size) {
    return FailedPrecondition("vocabulary {} has {} terms, the model {} expects {}", vocab_path,
                              vocabulary.size(), model_path, info.vocab_size);
  }
  const FeatureOptions features = ModelFeatureOptions(info);
  BenchmarkLoadOptions load;
  load.keep_scan_cloud = false;  // only the objects' points enter the model
  SGALIGN_ASSIGN_OR_RETURN(const BenchmarkSplit data,
                           LoadBenchmarkSplit(dataset, split, GraphSet::kGroundTruth, load));

  std::vector<double> joint_cosines;
  std::vector<double> object_cosines;
  int scenes = 0;
  int skipped = 0;
  double fp32_seconds = 0.0;
  double bf16_seconds = 0.0;
  EmbeddingWorkspace workspace;
  SceneEmbeddings e32;
  SceneEmbeddings e16;
  for (const SceneGraph& graph : data.subscenes) {
    StatusOr<SceneFeatures> scene = BuildSceneFeatures(graph, vocabulary, features);
    if (!scene.ok()) {
      // As the evaluation does: a sub-scene without enough objects has no embedding at all.
      if (scene.status().code() == StatusCode::kFailedPrecondition) {
        ++skipped;
        continue;
      }
      return scene.status();
    }
    const double t0 = ThreadCpuSeconds();
    SGALIGN_RETURN_IF_ERROR(fp32->Embed(*scene, scene->centre, info.trained, &workspace, &e32));
    const double t1 = ThreadCpuSeconds();
    SGALIGN_RETURN_IF_ERROR(bf16->Embed(*scene, scene->centre, info.trained, &workspace, &e16));
    fp32_seconds += t1 - t0;
    bf16_seconds += ThreadCpuSeconds() - t1;
    ++scenes;
    for (Eigen::Index r = 0; r < e32.joint.rows(); ++r) {
      joint_cosines.push_back(RowCosine(e16.joint, e32.joint, r));
      if (info.trained.Has(Modality::kObject)) {
        object_cosines.push_back(
            RowCosine(e16.of(Modality::kObject), e32.of(Modality::kObject), r));
      }
    }
  }
  std::cout << fmt::format(
      "{} split {}: {} sub-scenes embedded ({} without enough objects skipped), model {} "
      "(variant {}, modalities {}), FP32 on {} kernels vs BF16\n",
      dataset, split, scenes, skipped, model_path, info.variant, info.trained.ToString(),
      kernels::InstructionSetName(fp32->instruction_set()));
  PrintCosines("joint embedding cosine", joint_cosines);
  PrintCosines("object embedding (P) cosine", object_cosines);
  std::cout << fmt::format(
      "Embed() CPU time over the split: FP32 {:.3f} s, BF16 {:.3f} s ({:.2f}x)\n", fp32_seconds,
      bf16_seconds, bf16_seconds > 0.0 ? fp32_seconds / bf16_seconds : 0.0);
  return Status::Ok();
}

}  // namespace
}  // namespace sgalign::model

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: " << argv[0] << " DATASET SPLIT MODEL VOCAB\n";
    return 2;
  }
  if (!sgalign::model::kernels::CpuSupports(sgalign::model::kernels::Precision::kBf16)) {
    std::cerr << "this CPU has no AVX512-BF16: nothing to compare\n";
    return 3;
  }
  const sgalign::Status s = sgalign::model::Run(argv[1], argv[2], argv[3], argv[4]);
  if (!s.ok()) {
    std::cerr << s.ToString() << "\n";
    return 1;
  }
  return 0;
}

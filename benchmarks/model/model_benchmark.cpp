// SGAligner inference speed (docs/model-speed.md): one scene of 30 objects x 512 points,
// one thread, per kernel variant (argument 0: 0 baseline, 1 AVX2, 2 AVX-512, all FP32, and 3 the
// BF16 object encoder on the AVX-512 kernels, label "avx512-bf16"):
//   BM_EmbedScene    the whole Embed() call, all four modalities
//   BM_ObjectEncoder Embed() with P only: the PointNet (3->64->128->256, max-pool, 256->100);
//                    counter GFLOPs = its floating-point work per second
//   BM_GemmPeak      Eigen GEMM of the encoder's largest layer over the whole scene
//                    ((30*512) x 128 times 128 x 256), the machine's SGEMM reference
//
//   build-model/benchmarks/model/model_benchmark
//   build-model/benchmarks/model/model_benchmark --export-inputs=DIR
// The second form writes the benchmark's model, scene and the C++ embeddings as files for
// pytorch_reference.py (benchmarks/model/run_model_speed.sh runs both and prints the ratio).
#include <cstring>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "sgalign/io/npy.h"
#include "sgalign/model/random_init.h"
#include "sgalign/model/sgaligner_model.h"

namespace sgalign::model {
namespace {

constexpr int kObjects = 30;
constexpr int kPoints = 512;
constexpr int kVocab = 164;
constexpr std::uint64_t kModelSeed = 1;

// Floating-point operations of the object encoder for one scene (multiply-add = 2).
constexpr double kEncoderFlops =
    2.0 * kObjects * kPoints * (3.0 * 64 + 64.0 * 128 + 128.0 * 256) + 2.0 * kObjects * 256 * 100;
constexpr int kGemmRows = kObjects * kPoints;
constexpr double kGemmFlops = 2.0 * kGemmRows * 128 * 256;

// Objects as noisy box surfaces scattered over a 6 m x 6 m room; edges link each object to
// two others; histograms and attribute bags consistent with them.
SceneFeatures BenchmarkScene() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0F, 1.0F);
  std::normal_distribution<float> noise(0.0F, 0.005F);
  SceneFeatures scene;
  scene.scene_id = "benchmark";
  scene.num_points = kPoints;
  scene.points.resize(kObjects * kPoints, 3);
  scene.structure.resize(kObjects, 3);
  for (int o = 0; o < kObjects; ++o) {
    scene.object_ids.push_back(o + 1);
    const Eigen::Vector3f corner(6.0F * unit(rng), 6.0F * unit(rng), 0.0F);
    const Eigen::Vector3f size(0.3F + unit(rng), 0.3F + unit(rng), 0.2F + 1.5F * unit(rng));
    for (int p = 0; p < kPoints; ++p) {
      Eigen::Vector3f t(unit(rng), unit(rng), unit(rng));
      t[p % 3] = (p / 3) % 2 == 0 ? 0.0F : 1.0F;
      const Eigen::Vector3f q = corner + t.cwiseProduct(size) +
                                Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
      scene.points.row(o * kPoints + p) = q.transpose();
    }
    scene.structure.row(o) = -(corner + 0.5F * size).transpose();
  }
  scene.centre = scene.points.colwise().mean().transpose();
  scene.relationships = RowMatrixXf::Zero(kObjects, kRelationshipDims);
  scene.attributes = RowMatrixXf::Zero(kObjects, kVocab);
  std::uniform_int_distribution<int> other(0, kObjects - 1);
  std::uniform_int_distribution<int> predicate(1, kRelationshipDims - 1);
  std::uniform_int_distribution<int> word(0, kVocab - 1);
  for (int o = 0; o < kObjects; ++o) {
    for (int k = 0; k < 2; ++k) {
      const int t = other(rng);
      if (t == o) continue;
      scene.edges.push_back({o, t});
      const int pred = predicate(rng);
      scene.relationships(o, pred) += 1.0F;
      scene.relationships(t, pred) += 1.0F;
    }
    for (int k = 0; k < 3; ++k) scene.attributes(o, word(rng)) = 1.0F;
  }
  return scene;
}

ModelWeights BenchmarkWeights() {
  RandomInitOptions options;
  options.seed = kModelSeed;
  options.vocab_size = kVocab;
  options.num_points = kPoints;
  return RandomInitWeights(options);
}

kernels::InstructionSet IsaArg(const benchmark::State& state) {
  return static_cast<kernels::InstructionSet>(state.range(0));
}

// Argument 0 of the model benchmarks: an FP32 instruction set, or kBf16Variant.
constexpr int kBf16Variant = 3;

std::unique_ptr<SgalignerModel> ModelFor(benchmark::State& state, int threads = 1) {
  const bool bf16 = state.range(0) == kBf16Variant;
  const kernels::InstructionSet isa = bf16 ? kernels::InstructionSet::kAvx512 : IsaArg(state);
  const kernels::Precision precision = bf16 ? kernels::Precision::kBf16 : kernels::Precision::kFp32;
  state.SetLabel(bf16 ? "avx512-bf16" : std::string(kernels::InstructionSetName(isa)));
  if (!kernels::CpuSupports(isa) || !kernels::CpuSupports(precision)) {
    state.SkipWithError("this CPU cannot run these kernels");
    return nullptr;
  }
  ModelOptions options;
  options.threads = threads;
  options.instruction_set = isa;
  options.precision = precision;
  StatusOr<std::unique_ptr<SgalignerModel>> model =
      SgalignerModel::FromWeights(BenchmarkWeights(), options);
  if (!model.ok()) {
    state.SkipWithError(model.status().ToString().c_str());
    return nullptr;
  }
  return std::move(model).value();
}

void EmbedLoop(benchmark::State& state, const SgalignerModel& model, Modalities enabled) {
  const SceneFeatures scene = BenchmarkScene();
  EmbeddingWorkspace workspace;
  SceneEmbeddings out;
  for (auto _ : state) {
    const Status s = model.Embed(scene, scene.centre, enabled, &workspace, &out);
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      break;
    }
    benchmark::DoNotOptimize(out.joint.data());
    benchmark::ClobberMemory();
  }
}

void BM_EmbedScene(benchmark::State& state) {
  const auto model = ModelFor(state, static_cast<int>(state.range(1)));
  if (model == nullptr) return;
  EmbedLoop(state, *model, Modalities::All());
  state.counters["threads"] = static_cast<double>(state.range(1));
}

void BM_ObjectEncoder(benchmark::State& state) {
  const auto model = ModelFor(state);
  if (model == nullptr) return;
  EmbedLoop(state, *model, Modalities::Of(Modality::kObject));
  state.counters["GFLOPs"] = benchmark::Counter(kEncoderFlops * 1e-9 *
                                                static_cast<double>(state.iterations()),
                                                benchmark::Counter::kIsRate);
}

void BM_GemmPeak(benchmark::State& state) {
  const kernels::InstructionSet isa = IsaArg(state);
  state.SetLabel(std::string(kernels::InstructionSetName(isa)));
  if (!kernels::CpuSupports(isa)) {
    state.SkipWithError("this CPU cannot run these kernels");
    return;
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> unit(-1.0F, 1.0F);
  std::vector<float> a(static_cast<std::size_t>(kGemmRows) * 128);
  std::vector<float> b(256 * 128);
  std::vector<float> c(static_cast<std::size_t>(kGemmRows) * 256);
  for (float& v : a) v = unit(rng);
  for (float& v : b) v = unit(rng);
  const kernels::EncoderKernels& k = kernels::KernelsFor(isa);
  for (auto _ : state) {
    k.gemm_abt(a.data(), b.data(), c.data(), kGemmRows, 128, 256);
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOPs"] = benchmark::Counter(kGemmFlops * 1e-9 *
                                                static_cast<double>(state.iterations()),
                                                benchmark::Counter::kIsRate);
}

void IsaArgs(benchmark::internal::Benchmark* b) {
  for (int isa = 0; isa <= 2; ++isa) b->Arg(isa);
}

void VariantArgs(benchmark::internal::Benchmark* b) {
  for (int variant = 0; variant <= kBf16Variant; ++variant) b->Arg(variant);
}

BENCHMARK(BM_EmbedScene)
    ->ArgsProduct({{0, 1, 2, kBf16Variant}, {1}})
    ->Args({2, 2})
    ->Args({kBf16Variant, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);
BENCHMARK(BM_ObjectEncoder)->Apply(VariantArgs)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_GemmPeak)->Apply(IsaArgs)->Unit(benchmark::kMillisecond)->MinTime(1.0);

template <typename Matrix>
Status WriteMatrix(const std::filesystem::path& file, const Matrix& m,
                   std::vector<std::size_t> shape) {
  return WriteNpyFloat32(file, shape,
                         std::span<const float>(m.data(), static_cast<std::size_t>(m.size())));
}

// Writes DIR/model.safetensors, DIR/scene/*.npy (the SceneFeatures arrays in the feature
// export's shapes) and DIR/cpp/{joint,P,S,R,A}.npy (this build's embeddings, origin = the
// scene's centre).
Status ExportInputs(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir / "scene");
  std::filesystem::create_directories(dir / "cpp");
  const ModelWeights weights = BenchmarkWeights();
  SGALIGN_RETURN_IF_ERROR(SaveModelWeights(dir / "model.safetensors", weights));
  const SceneFeatures scene = BenchmarkScene();
  const auto n = static_cast<std::size_t>(kObjects);
  SGALIGN_RETURN_IF_ERROR(WriteMatrix(dir / "scene" / "points.npy", scene.points,
                                      {n, static_cast<std::size_t>(kPoints), 3}));
  SGALIGN_RETURN_IF_ERROR(WriteMatrix(dir / "scene" / "structure.npy", scene.structure, {n, 3}));
  SGALIGN_RETURN_IF_ERROR(WriteMatrix(dir / "scene" / "relationships.npy", scene.relationships,
                                      {n, static_cast<std::size_t>(kRelationshipDims)}));
  SGALIGN_RETURN_IF_ERROR(WriteMatrix(dir / "scene" / "attributes.npy", scene.attributes,
                                      {n, static_cast<std::size_t>(kVocab)}));
  SGALIGN_RETURN_IF_ERROR(WriteMatrix(dir / "scene" / "centre.npy", scene.centre, {3}));
  std::vector<std::int32_t> edges;
  for (const auto& [s, t] : scene.edges) {
    edges.push_back(s);
    edges.push_back(t);
  }
  SGALIGN_RETURN_IF_ERROR(WriteNpyInt32(dir / "scene" / "edges.npy", {scene.edges.size(), 2},
                                        edges));

  SGALIGN_ASSIGN_OR_RETURN(const auto model, SgalignerModel::FromWeights(weights));
  SceneEmbeddings out;
  SGALIGN_RETURN_IF_ERROR(model->Embed(scene, scene.centre, Modalities::All(), &out));
  SGALIGN_RETURN_IF_ERROR(WriteMatrix(dir / "cpp" / "joint.npy", out.joint, {n, 400}));
  for (const Modality m : kModalityOrder) {
    SGALIGN_RETURN_IF_ERROR(WriteMatrix(dir / "cpp" / (std::string(1, ModalityLetter(m)) + ".npy"),
                                        out.of(m), {n, 100}));
  }
  return Status::Ok();
}

}  // namespace
}  // namespace sgalign::model

int main(int argc, char** argv) {
  constexpr std::string_view kExport = "--export-inputs=";
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg.substr(0, kExport.size()) == kExport) {
      const sgalign::Status s = sgalign::model::ExportInputs(std::string(arg.substr(kExport.size())));
      if (!s.ok()) {
        std::cerr << s.ToString() << "\n";
        return 1;
      }
      return 0;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

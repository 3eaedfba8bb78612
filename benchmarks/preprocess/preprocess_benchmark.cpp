// Pre-processing speed: farthest point sampling (objects/s at 1k, 5k and 20k points to 512),
// convex-hull barycentres, and BuildSceneFeatures on a 30-object scene.
//
//   build-pre/benchmarks/preprocess/preprocess_benchmark
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "sgalign/preprocess/convex_hull.h"
#include "sgalign/preprocess/farthest_point_sampling.h"
#include "sgalign/preprocess/scene_features_builder.h"

namespace sgalign {
namespace {

// Points on the surface of a box with sensor-like noise: the shape of a real object cloud.
std::vector<Eigen::Vector3f> ObjectCloud(int n, unsigned seed, const Eigen::Vector3f& size) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  std::normal_distribution<float> noise(0.0F, 0.003F);
  std::vector<Eigen::Vector3f> pts(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3f t(u(gen), u(gen), u(gen));
    t[i % 3] = (i / 3) % 2 == 0 ? 0.0F : 1.0F;
    pts[static_cast<std::size_t>(i)] =
        t.cwiseProduct(size) + Eigen::Vector3f(noise(gen), noise(gen), noise(gen));
  }
  return pts;
}

void BM_FarthestPointSample(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  const auto pts = ObjectCloud(n, 1, Eigen::Vector3f(0.8F, 0.6F, 1.0F));
  std::uint64_t seed = 0;
  for (auto _ : state) {
    auto idx = FarthestPointSample(pts, kDefaultSampledPoints, seed++);
    benchmark::DoNotOptimize(idx);
  }
  state.SetItemsProcessed(state.iterations());  // items = objects
  state.SetLabel("objects/s, " + std::to_string(n) + " -> 512 points");
}
BENCHMARK(BM_FarthestPointSample)->Arg(1000)->Arg(5000)->Arg(20000)->Unit(benchmark::kMicrosecond);

void BM_ConvexHullBarycentre(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  const auto pts = ObjectCloud(n, 2, Eigen::Vector3f(0.8F, 0.6F, 1.0F));
  for (auto _ : state) {
    auto h = ConvexHullBarycentre(pts);
    benchmark::DoNotOptimize(h);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ConvexHullBarycentre)->Arg(1000)->Arg(5000)->Arg(20000)->Unit(benchmark::kMicrosecond);

// A sub-scene like the benchmark's: 30 objects, about 25k points (walls and floor large, many
// small objects), 300 relationships, 2-3 attribute words each.
SceneGraph ThirtyObjectScene() {
  std::mt19937 gen(7);
  std::uniform_int_distribution<int> small(80, 900);
  std::uniform_int_distribution<int> pick(0, 29);
  std::uniform_int_distribution<int> predicate(1, 40);
  SceneGraph g;
  g.scene_id = "bench-scene";
  for (int i = 0; i < 30; ++i) {
    SceneObject o;
    o.id = i + 1;
    const int n = i < 4 ? 3000 : small(gen);
    const Eigen::Vector3f size = i < 4 ? Eigen::Vector3f(4.0F, 0.05F, 2.6F)
                                       : Eigen::Vector3f(0.5F, 0.4F, 0.8F);
    auto pts = ObjectCloud(n, static_cast<unsigned>(i), size);
    const Eigen::Vector3f offset(0.1F * static_cast<float>(i), 0.05F * static_cast<float>(i), 0);
    for (auto& p : pts) p += offset;
    o.points.xyz = std::move(pts);
    o.attributes = {{"color", {"white"}}, {"material", {"wooden"}}};
    g.objects.push_back(std::move(o));
  }
  for (int r = 0; r < 300; ++r) {
    g.relationships.push_back({pick(gen) + 1, pick(gen) + 1, predicate(gen)});
  }
  return g;
}

void BM_BuildSceneFeatures(benchmark::State& state) {
  const SceneGraph scene = ThirtyObjectScene();
  const auto vocab = AttributeVocabulary::FromTerms({{"color", "white"}, {"material", "wooden"}});
  FeatureOptions options;
  for (auto _ : state) {
    auto f = BuildSceneFeatures(scene, *vocab, options);
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations());  // items = scenes
  state.SetLabel(std::to_string(scene.TotalObjectPoints()) + " points, 30 objects");
}
BENCHMARK(BM_BuildSceneFeatures)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sgalign

BENCHMARK_MAIN();

// The cost of a global mosaic's pair screening (pair_screening.h) against the batch size: N
// scenes of `objects` objects with 400-wide joint embeddings (P, S, R, A), every N(N-1)/2 pairs
// scored and the candidates chosen. The embedding itself is per scene (linear in N) and not
// timed here. Figures: docs/mosaicking.md, "Cost of the screening".
//
//   build/benchmarks/mosaic/pair_screening_benchmark --benchmark_counters_tabular=true
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "sgalign/matching/pair_screening.h"

namespace sgalign {
namespace {

constexpr int kWidth = 400;  // the joint embedding of the four modalities

std::vector<ScreeningEmbedding> RandomScenes(int n, int objects, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.F, 1.F);
  std::uniform_int_distribution<int> count(objects / 2, objects + objects / 2);
  std::vector<ScreeningEmbedding> out;
  for (int s = 0; s < n; ++s) {
    RowMatrixXf rows(count(rng), kWidth);
    for (Eigen::Index i = 0; i < rows.size(); ++i) rows.data()[i] = normal(rng);
    out.push_back(MakeScreeningEmbedding(rows));
  }
  return out;
}

void BM_ScreenPairs(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int objects = static_cast<int>(state.range(1));
  const std::vector<ScreeningEmbedding> scenes = RandomScenes(n, objects, 7);
  std::vector<const ScreeningEmbedding*> pointers;
  for (const ScreeningEmbedding& s : scenes) pointers.push_back(&s);
  const PairScreeningConfig config;  // the defaults: top 4 per scene + score >= 0.8
  std::size_t candidates = 0;
  for (auto _ : state) {
    auto screened = ScreenPairs(pointers, config);
    if (!screened.ok()) {
      state.SkipWithError(screened.status().ToString().c_str());
      break;
    }
    candidates = screened->candidates.size();
    benchmark::DoNotOptimize(screened->candidates.data());
  }
  const double pairs = static_cast<double>(n) * (n - 1) / 2.0;
  state.counters["pairs"] = pairs;
  state.counters["candidates"] = static_cast<double>(candidates);
  // Seconds per pair (printed in the benchmark's time unit, here microseconds).
  state.counters["per_pair"] = benchmark::Counter(
      pairs, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ScreenPairs)
    ->ArgsProduct({{100, 200, 1000}, {24}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One pair on its own: the matrix product and the counts of PairAlignmentScore.
void BM_PairAlignmentScore(benchmark::State& state) {
  const std::vector<ScreeningEmbedding> scenes =
      RandomScenes(2, static_cast<int>(state.range(0)), 9);
  for (auto _ : state) benchmark::DoNotOptimize(PairAlignmentScore(scenes[0], scenes[1]));
}
BENCHMARK(BM_PairAlignmentScore)->Arg(24)->Arg(48)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sgalign

BENCHMARK_MAIN();

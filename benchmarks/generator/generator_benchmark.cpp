// Speed of the benchmark generator's stages (docs/benchmark-data.md, "Generation time"): room
// layout, relationships, scan sampling, one depth-buffer frame, the sub-scene cut of a whole
// walk, and the tiny preset end to end.
//
//   build/benchmarks/generator/generator_benchmark --benchmark_min_time=1
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "sgalign/generator/benchmark_generator.h"
#include "sgalign/generator/camera.h"
#include "sgalign/generator/relationships.h"
#include "sgalign/generator/room_layout.h"
#include "sgalign/generator/scan_sampling.h"
#include "sgalign/generator/subscenes.h"

namespace sgalign::generator {
namespace {

// One living room with its scan and walk, built once.
struct ScannedRoom {
  Room room;
  std::vector<Relationship> relationships;
  SceneGraph scan;
  std::vector<Eigen::Isometry3f> trajectory;

  static const ScannedRoom& Get() {
    static const ScannedRoom instance = [] {
      ScannedRoom s;
      Rng rng(2024);
      s.room = GenerateRoom(RoomType::kLivingRoom, LayoutParams{}, rng);
      s.relationships = DeriveRelationships(s.room, RelationshipParams{}, rng);
      s.scan = SampleScan("bench", s.room, Eigen::Isometry3f::Identity(), s.relationships,
                          ScanSamplingParams{}, rng);
      s.trajectory = GenerateTrajectory(s.room, TrajectoryParams{}, rng);
      return s;
    }();
    return instance;
  }
};

void BM_GenerateRoom(benchmark::State& state) {
  std::uint64_t seed = 0;
  for (auto _ : state) {
    Rng rng(++seed);
    Room room = GenerateRoom(DrawRoomType(rng), LayoutParams{}, rng);
    benchmark::DoNotOptimize(room.objects.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel("rooms");
}
BENCHMARK(BM_GenerateRoom)->Unit(benchmark::kMillisecond);

void BM_DeriveRelationships(benchmark::State& state) {
  const ScannedRoom& s = ScannedRoom::Get();
  std::uint64_t seed = 0;
  for (auto _ : state) {
    Rng rng(++seed);
    auto rels = DeriveRelationships(s.room, RelationshipParams{}, rng);
    benchmark::DoNotOptimize(rels.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::to_string(s.room.objects.size()) + " objects");
}
BENCHMARK(BM_DeriveRelationships)->Unit(benchmark::kMillisecond);

void BM_SampleScan(benchmark::State& state) {
  const ScannedRoom& s = ScannedRoom::Get();
  std::uint64_t seed = 0;
  for (auto _ : state) {
    Rng rng(++seed);
    SceneGraph scan = SampleScan("bench", s.room, Eigen::Isometry3f::Identity(), s.relationships,
                                 ScanSamplingParams{}, rng);
    benchmark::DoNotOptimize(scan.objects.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.scan.scan_cloud->points.size()));
  state.SetLabel("points");
}
BENCHMARK(BM_SampleScan)->Unit(benchmark::kMillisecond);

void BM_DepthBufferFrame(benchmark::State& state) {
  const ScannedRoom& s = ScannedRoom::Get();
  const auto& points = s.scan.scan_cloud->points.xyz;
  DepthBuffer buffer(points);
  std::vector<std::uint8_t> visible(points.size(), 0);
  std::size_t frame = 0;
  for (auto _ : state) {
    std::fill(visible.begin(), visible.end(), 0);
    const std::size_t n = buffer.MarkVisible(s.trajectory[frame % s.trajectory.size()], PinholeCamera{},
                                             DepthTestParams{}, visible, frame);
    benchmark::DoNotOptimize(n);
    ++frame;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::to_string(points.size()) + "-point scan, frames");
}
BENCHMARK(BM_DepthBufferFrame)->Unit(benchmark::kMicrosecond);

void BM_CutSubscenes(benchmark::State& state) {
  const ScannedRoom& s = ScannedRoom::Get();
  std::uint64_t seed = 0;
  for (auto _ : state) {
    Rng rng(++seed);
    auto cuts = CutSubscenes(s.scan.scan_cloud->points.xyz, s.trajectory, PinholeCamera{}, DepthTestParams{},
                             SubsceneParams{}, rng);
    benchmark::DoNotOptimize(cuts.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::to_string(s.trajectory.size()) + "-frame walks");
}
BENCHMARK(BM_CutSubscenes)->Unit(benchmark::kMillisecond);

// The tiny preset (10 scans) written to a temporary folder; range(0) threads.
void BM_GenerateTinyPreset(benchmark::State& state) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("sgalign-bench-tiny-" + std::to_string(std::random_device{}()));
  auto config = PresetConfig("tiny", 1);
  config->threads = static_cast<int>(state.range(0));
  config->overwrite = true;
  for (auto _ : state) {
    auto summary = GenerateBenchmark(*config, dir);
    if (!summary.ok()) {
      state.SkipWithError(summary.status().ToString().c_str());
      break;
    }
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  state.SetItemsProcessed(state.iterations() * (config->train_rooms + config->val_rooms + config->test_rooms));
  state.SetLabel("rooms");
}
BENCHMARK(BM_GenerateTinyPreset)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sgalign::generator

BENCHMARK_MAIN();

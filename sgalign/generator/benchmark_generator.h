// Start here: generates the whole 3RScan-like benchmark (benchmark.md) into a folder with the
// layout of docs/benchmark-data.md, from a preset and a seed.
//
//   auto config = PresetConfig("small", 7);
//   auto summary = GenerateBenchmark(*config, "out/bench-small", progress_callback);
//
// Work is split by room (a reference scan and its rescans), one job per room on a pool of
// config.threads threads. Every room has its own random stream derived from the seed and its
// index, and every file is written in a fixed order, so the same preset and seed give
// byte-identical output whatever the number of threads.
//
// Failure: a Status (FAILED_PRECONDITION when the output folder is not empty and overwrite is
// off, UNAVAILABLE when a file cannot be written, INVALID_ARGUMENT for a bad configuration).
// On failure the folder may hold part of the benchmark; manifest.json is written last, so a
// folder without it is incomplete.
// Thread-safety: GenerateBenchmark may be called from any thread; it starts and joins its own.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>

#include "sgalign/core/status.h"
#include "sgalign/generator/camera.h"
#include "sgalign/generator/capture.h"
#include "sgalign/generator/noise.h"
#include "sgalign/generator/relationships.h"
#include "sgalign/generator/rescans.h"
#include "sgalign/generator/room_layout.h"
#include "sgalign/generator/scan_sampling.h"
#include "sgalign/generator/subscenes.h"

namespace sgalign::generator {

inline constexpr std::string_view kGeneratorVersion = "sgalign-benchmark-generator 2.0";

struct BenchmarkConfig {
  std::string preset = "custom";
  std::uint64_t seed = 0;
  // Splits are made of rooms (a reference scan and its rescans stay in one split, as 3RScan's);
  // each room has 1 + a draw of rescan_weights scans.
  int train_rooms = 2;
  int val_rooms = 2;
  int test_rooms = 2;
  int threads = 2;
  bool overwrite = false;
  // Rescans per room: weights of 0, 1, 2, ... rescans (3RScan: about 3.1 scans per room).
  std::vector<double> rescan_weights = {0.10, 0.20, 0.35, 0.25, 0.10};
  LayoutParams layout;
  ClutterParams clutter;
  RelationshipParams relationships;
  ScanSamplingParams sampling;
  CaptureParams capture;
  TrajectoryParams trajectory;
  PinholeCamera camera;
  DepthTestParams depth;
  SubsceneParams subscenes;
  MoveParams move;
  RescanParams rescans;
  NoiseParams noise;
  PredictionParams prediction;
};

// "tiny" (2 + 2 + 2 rooms: unit tests, seconds), "small" (21 train, 12 validation and 24 test
// rooms, about 175 scans: CI-size evaluation whose test figures move by less than 0.01 between
// seeds), "full" (about the paper's split sizes: 386 train, 26 validation and 52 test rooms,
// about 1180 / 80 / 160 scans). INVALID_ARGUMENT for another name.
StatusOr<BenchmarkConfig> PresetConfig(std::string_view preset, std::uint64_t seed);

struct GenerationProgress {
  int scans_done = 0;
  int scans_total = 0;
  double elapsed_seconds = 0;
};
// Called after each room, from a worker thread, never concurrently with itself.
using ProgressCallback = std::function<void(const GenerationProgress&)>;

struct SplitCounts {
  int rooms = 0;
  int scans = 0;
  int subscenes = 0;
  int pairs = 0;
  int non_overlapping_pairs = 0;
};

struct BenchmarkSummary {
  std::map<std::string, SplitCounts> splits;  // "train", "val", "test"
  int rooms = 0;
  double seconds = 0;
};

StatusOr<BenchmarkSummary> GenerateBenchmark(const BenchmarkConfig& config,
                                             const std::filesystem::path& out_dir,
                                             const ProgressCallback& progress = {});

}  // namespace sgalign::generator

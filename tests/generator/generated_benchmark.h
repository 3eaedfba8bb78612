// Helpers shared by the generator and dataset tests: a temporary folder and a "tiny" benchmark
// (10 scans, about a second to generate) read by many tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sgalign/generator/benchmark_generator.h"

namespace sgalign::testing {

// A fresh folder under the system's temporary folder, removed on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "sgalign-bench") {
    path_ = std::filesystem::temp_directory_path() /
            (prefix + "-" + std::to_string(std::random_device{}()) + "-" +
             std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline constexpr std::uint64_t kTinySeed = 11;

// The tiny preset generated with `seed` (2 threads), shared by every test of a program.
//
// With SGALIGN_TINY_CACHE_DIR defined (the build tree), the benchmark is generated once per test
// binary and seed and reused by the other processes of the same binary (CTest runs each test in
// its own process): it lives in <cache>/tiny-<seed>-<identity of the binary>, written under a
// temporary name and renamed into place, so that concurrent processes never see a partial one.
// A rebuilt binary has another identity and regenerates (older entries of the seed are removed,
// so each test binary needs a cache folder of its own).
// Without it, each process generates its own copy in a temporary folder.
// Fails the calling test when generation fails.
class TinyBenchmark {
 public:
  static const TinyBenchmark& Get(std::uint64_t seed = kTinySeed) {
    static std::map<std::uint64_t, std::unique_ptr<TinyBenchmark>> cache;
    auto& slot = cache[seed];
    if (!slot) slot.reset(new TinyBenchmark(seed));
    return *slot;
  }
  const std::filesystem::path& root() const { return root_; }
  bool ok() const { return ok_; }
  const generator::BenchmarkSummary& summary() const { return summary_; }

 private:
  explicit TinyBenchmark(std::uint64_t seed) {
#ifdef SGALIGN_TINY_CACHE_DIR
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path cache = SGALIGN_TINY_CACHE_DIR;
    const std::string prefix = "tiny-" + std::to_string(seed) + "-";
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const auto stamp = fs::last_write_time(self, ec).time_since_epoch().count();
      const std::string name = prefix + std::to_string(fs::file_size(self, ec)) + "-" + std::to_string(stamp);
      root_ = cache / name;
      if (!fs::exists(root_ / "manifest.json")) {
        fs::create_directories(cache, ec);
        for (const auto& entry : fs::directory_iterator(cache, ec)) {
          const std::string other = entry.path().filename().string();
          if (other.rfind(prefix, 0) == 0 && other != name && other.find(".tmp") == std::string::npos) {
            fs::remove_all(entry.path(), ec);
          }
        }
        TempDir scratch("tiny-scratch");
        const fs::path tmp = cache / (name + ".tmp" + scratch.path().filename().string());
        if (Generate(seed, tmp)) {
          fs::rename(tmp, root_, ec);  // fails when another process was first: use theirs
          fs::remove_all(tmp, ec);
        }
        if (!fs::exists(root_ / "manifest.json")) {
          ADD_FAILURE() << "no tiny benchmark at " << root_;
          return;
        }
      }
      ok_ = ReadSummary();
      return;
    }
#endif
    own_ = std::make_unique<TempDir>("sgalign-tiny-" + std::to_string(seed));
    root_ = own_->path();
    ok_ = Generate(seed, root_) && ReadSummary();
  }

  static bool Generate(std::uint64_t seed, const std::filesystem::path& dir) {
    auto config = generator::PresetConfig("tiny", seed);
    if (!config.ok()) {
      ADD_FAILURE() << config.status().ToString();
      return false;
    }
    config->overwrite = true;
    config->threads = 2;
    auto summary = generator::GenerateBenchmark(*config, dir);
    if (!summary.ok()) {
      ADD_FAILURE() << summary.status().ToString();
      return false;
    }
    return true;
  }

  // The split counts, from manifest.json (the same numbers GenerateBenchmark returns).
  bool ReadSummary() {
    std::ifstream in(root_ / "manifest.json");
    const auto manifest = nlohmann::json::parse(in, nullptr, false);
    if (manifest.is_discarded() || !manifest.contains("splits")) {
      ADD_FAILURE() << root_ << ": unreadable manifest.json";
      return false;
    }
    summary_.rooms = manifest.value("rooms", 0);
    for (const auto& [split, counts] : manifest["splits"].items()) {
      generator::SplitCounts& c = summary_.splits[split];
      c.scans = counts.value("scans", 0);
      c.subscenes = counts.value("subscenes", 0);
      c.pairs = counts.value("pairs", 0);
      c.non_overlapping_pairs = counts.value("non_overlapping_pairs", 0);
    }
    return true;
  }

  std::unique_ptr<TempDir> own_;
  std::filesystem::path root_;
  bool ok_ = false;
  generator::BenchmarkSummary summary_;
};

}  // namespace sgalign::testing

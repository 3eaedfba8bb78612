// `sgalign stats DIR [--json FILE]`: statistics of a generated (or real) benchmark, computed by
// reading its files back through the loaders, next to the real 3RScan/3DSSG figures
// (sgalign/dataset/benchmark_stats.h). Prints markdown on stdout; --json also writes them as JSON.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "sgalign/dataset/benchmark_stats.h"
#include "sgalign/io/file_io.h"
#include "tools/commands.h"

namespace sgalign::cli {
namespace {

struct StatsOptions {
  std::string root;
  std::string json;
};

int RunStats(const StatsOptions& options) {
  auto stats = ComputeBenchmarkStats(options.root);
  if (!stats.ok()) {
    fmt::print(stderr, "stats: {}\n", stats.status().ToString());
    return 1;
  }
  fmt::print("{}", FormatBenchmarkStats(*stats));
  if (!options.json.empty()) {
    const Status s = WriteFileAtomically(options.json, BenchmarkStatsJson(*stats));
    if (!s.ok()) {
      fmt::print(stderr, "stats: {}\n", s.ToString());
      return 1;
    }
  }
  return 0;
}

}  // namespace

void AddStatsCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<StatsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "stats", "Statistics of a benchmark folder, next to the real 3RScan/3DSSG figures");
  cmd->add_option("dir", options->root, "benchmark folder (sgalign generate --out)")->required();
  cmd->add_option("--json", options->json, "also write the statistics as JSON to this file");
  cmd->callback([options, exit_code] { *exit_code = RunStats(*options); });
}

}  // namespace sgalign::cli

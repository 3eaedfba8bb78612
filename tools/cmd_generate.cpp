// `sgalign generate --preset {tiny,small,full} --seed N --out DIR [--labels-only-noise]
// [--threads N] [--overwrite]`: generates the 3RScan-like benchmark into DIR with the layout of
// docs/benchmark-data.md, calibrated to real 3RScan (`sgalign stats` prints the realism rows next
// to the real figures). --labels-only-noise gives the
// earlier noise scenarios (iv)/(v), where a wrong label leaves the attribute words as they were.
// Progress (scans done / total, elapsed, ETA) goes to stderr; a summary of the counts per split
// to stdout. The same preset and seed give byte-identical files.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "sgalign/generator/benchmark_generator.h"
#include "tools/commands.h"

namespace sgalign::cli {
namespace {

struct GenerateOptions {
  std::string preset = "small";
  std::uint64_t seed = 1;
  std::string out;
  int threads = 2;
  bool overwrite = false;
  bool quiet = false;
  bool labels_only_noise = false;
};

int RunGenerate(const GenerateOptions& options) {
  auto config = generator::PresetConfig(options.preset, options.seed);
  if (!config.ok()) {
    fmt::print(stderr, "generate: {}\n", config.status().message());
    return 2;
  }
  config->threads = options.threads;
  config->noise.wrong_label_attributes = !options.labels_only_noise;
  config->overwrite = options.overwrite;
  const bool quiet = options.quiet;
  auto progress = [quiet](const generator::GenerationProgress& p) {
    if (quiet) return;
    const double rate = p.elapsed_seconds > 0 ? p.scans_done / p.elapsed_seconds : 0.0;
    const double eta = rate > 0 ? (p.scans_total - p.scans_done) / rate : 0.0;
    fmt::print(stderr, "\rgenerate: {}/{} scans, {:.0f} s elapsed, ETA {:.0f} s   ", p.scans_done,
               p.scans_total, p.elapsed_seconds, eta);
    if (p.scans_done == p.scans_total) fmt::print(stderr, "\n");
    std::fflush(stderr);
  };
  auto summary = generator::GenerateBenchmark(*config, options.out, progress);
  if (!summary.ok()) {
    fmt::print(stderr, "\ngenerate: {}\n", summary.status().ToString());
    return 1;
  }
  fmt::print("benchmark {} (preset {}, seed {}): {} rooms in {:.1f} s\n", options.out, options.preset,
             options.seed, summary->rooms, summary->seconds);
  for (const char* split : {"train", "val", "test"}) {
    const auto& c = summary->splits.at(split);
    fmt::print("  {:<5} rooms {:>4}  scans {:>5}  sub-scenes {:>6}  pairs {:>6}  non-overlapping pairs {:>6}\n",
               split, c.rooms, c.scans, c.subscenes, c.pairs, c.non_overlapping_pairs);
  }
  return 0;
}

}  // namespace

void AddGenerateCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<GenerateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "generate", "Generate the 3RScan-like benchmark (scans, sub-scenes, pairs, noise sets)");
  cmd->add_option("--preset", options->preset, "tiny, small or full")
      ->check(CLI::IsMember({"tiny", "small", "full"}));
  cmd->add_option("--seed", options->seed, "random seed (same seed, same bytes)");
  cmd->add_option("--out", options->out, "output folder (must be empty unless --overwrite)")->required();
  cmd->add_option("--threads", options->threads, "worker threads (0: all cores)")
      ->check(CLI::Range(0, 256));
  cmd->add_flag("--labels-only-noise", options->labels_only_noise,
                "noise (iv)/(v): a wrong label keeps the object's attribute words (earlier sets)");
  cmd->add_flag("--overwrite", options->overwrite, "replace a benchmark already in the folder");
  cmd->add_flag("--quiet", options->quiet, "no progress on stderr");
  cmd->callback([options, exit_code] { *exit_code = RunGenerate(*options); });
}

}  // namespace sgalign::cli

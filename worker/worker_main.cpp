// `sgalign-worker`: takes jobs from the Redis backend the front ends share, runs SGAligner on
// them, stores the results. Scale by running more of them, on any machine that reaches Redis.
// Flags: worker_flags.h; shutdown: worker_process.h; data layout: docs/redis-backend.md.
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "sgalign/pipeline/pipeline.h"
#include "worker/worker_flags.h"
#include "worker/worker_process.h"

int main(int argc, char** argv) {
  CLI::App app{"sgalign-worker: runs scene-graph alignment jobs from the Redis queue"};
  sgalign::worker::WorkerFlags flags;
  sgalign::worker::AddWorkerFlags(app, &flags);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  spdlog::set_level(spdlog::level::from_str(flags.log_level));
  auto settings = sgalign::worker::WorkerSettingsFromFlags(flags);
  if (!settings.ok()) {
    std::cerr << "sgalign-worker: " << settings.status().ToString() << "\n";
    return 2;
  }
  if (flags.model.empty() || flags.vocab.empty()) {
    std::cerr << "sgalign-worker: --model and --vocab are required (the SGAligner weights and "
                 "their attribute vocabulary)\n";
    return 2;
  }
  return sgalign::worker::RunWorkerProcess(
      *settings, [](const sgalign::PipelineConfig& config) {
        return sgalign::CreateAlignmentPipeline(config);
      });
}

// `sgalign-scripted-worker`: the sgalign-worker process (worker/worker_process.h, the same
// flags, backend, worker loop, metrics and signal handling) around a ScriptedPipeline instead
// of the SGAligner model, for the Redis fault tests. SGALIGN_TEST_SLOW_MS sets how long a
// "slow" job takes (default 3000).
#include <cstdlib>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "tests/service/redis/scripted_pipeline.h"
#include "worker/worker_flags.h"
#include "worker/worker_process.h"

int main(int argc, char** argv) {
  CLI::App app{"sgalign-scripted-worker: sgalign-worker with a scripted pipeline (tests)"};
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
    std::cerr << "sgalign-scripted-worker: " << settings.status().ToString() << "\n";
    return 2;
  }
  const char* slow_env = std::getenv("SGALIGN_TEST_SLOW_MS");
  const std::chrono::milliseconds slow(slow_env != nullptr ? std::atoi(slow_env) : 3000);
  return sgalign::worker::RunWorkerProcess(
      *settings,
      [slow](const sgalign::PipelineConfig&)
          -> sgalign::StatusOr<std::unique_ptr<sgalign::AlignmentPipeline>> {
        return std::unique_ptr<sgalign::AlignmentPipeline>(
            std::make_unique<sgalign::testing::ScriptedPipeline>(slow));
      });
}

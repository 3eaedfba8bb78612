// `sgalign-worker`: takes jobs from the Redis backend the front ends share, runs SGAligner on
// them, stores the results. Scale by running more of them, on any machine that reaches Redis.
// Flags: worker_flags.h; shutdown: worker_process.h; data layout: docs/redis-backend.md.
#include <iostream>
#include <memory>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "service/server/served_model.h"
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
  // The shipped model unless --model says otherwise; never a random-init model by accident.
  return sgalign::worker::RunWorkerProcess(
      *settings,
      [](const sgalign::PipelineConfig& config)
          -> sgalign::StatusOr<std::unique_ptr<sgalign::AlignmentPipeline>> {
        sgalign::service::ModelSelection selection;
        selection.model = config.model_path;
        selection.vocab = config.vocabulary_path;
        selection.search_dirs = sgalign::service::DefaultModelDirs();
        selection.random_fallback = false;
        SGALIGN_ASSIGN_OR_RETURN(sgalign::service::ServedModel served,
                                 sgalign::service::LoadServedModel(selection, config));
        if (served.random_init) {
          spdlog::warn("sgalign-worker: serving a {}", served.Describe());
        } else {
          spdlog::info("sgalign-worker: serving {}", served.Describe());
        }
        return std::move(served.pipeline);
      });
}

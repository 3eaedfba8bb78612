// `sgalign-server`: the front end (gRPC + REST + metrics) and, by default, in-process workers
// over the embedded queue: one process serves everything. With --redis it shares a Redis
// backend with other front ends and `sgalign-worker` processes. Flags: server_flags.h and
// docs/service.md. SIGTERM or SIGINT shut it down gracefully.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "service/backend.h"
#include "service/server/alignment_server.h"
#include "service/server/server_flags.h"
#include "service/shutdown_signal.h"
#include "sgalign/pipeline/pipeline.h"
#ifdef SGALIGN_HAVE_PIPELINE
#include "service/server/served_model.h"
#endif
#ifdef SGALIGN_HAVE_REDIS
#include "service/redis/redis_backend.h"
#endif

namespace {

using sgalign::StatusOr;
using sgalign::service::ServerFlags;
using sgalign::service::ServiceBackend;

StatusOr<ServiceBackend> MakeBackend(const ServerFlags& flags) {
  SGALIGN_ASSIGN_OR_RETURN(const sgalign::service::QueueDepthBudgets budgets,
                           sgalign::service::QueueDepthBudgetsFromFlags(flags));
  if (flags.redis.empty()) {
    sgalign::service::EmbeddedQueueOptions queue;
    queue.max_depth = budgets.bulk;
    queue.max_priority_depth = budgets.priority;
    queue.visibility_timeout = std::chrono::seconds(flags.visibility_timeout_s);
    sgalign::service::EmbeddedStoreOptions store;
    store.result_ttl = std::chrono::seconds(flags.result_ttl_s);
    store.scene_ttl = std::chrono::seconds(flags.scene_ttl_s);
    return sgalign::service::NewEmbeddedBackend(queue, store);
  }
#ifdef SGALIGN_HAVE_REDIS
  sgalign::redis::RedisBackendOptions options;
  options.queue.max_depth = budgets.bulk;
  options.queue.max_priority_depth = budgets.priority;
  options.queue.visibility_timeout = std::chrono::seconds(flags.visibility_timeout_s);
  options.store.result_ttl = std::chrono::seconds(flags.result_ttl_s);
  options.store.scene_ttl = std::chrono::seconds(flags.scene_ttl_s);
  return sgalign::redis::CreateRedisBackendFromUrl(flags.redis, options);
#else
  return sgalign::Unimplemented("this build has no Redis backend; leave --redis empty");
#endif
}

StatusOr<std::unique_ptr<sgalign::AlignmentPipeline>> MakePipeline(const ServerFlags& flags) {
#ifdef SGALIGN_HAVE_PIPELINE
  sgalign::service::ModelSelection selection;
  selection.model = flags.model;
  selection.vocab = flags.vocab;
  selection.search_dirs = sgalign::service::DefaultModelDirs();
  sgalign::PipelineConfig config;
  // ServerOptionsFromFlags has refused any other name.
  config.precision =
      sgalign::model::kernels::PrecisionFromName(flags.precision).value_or(config.precision);
  SGALIGN_ASSIGN_OR_RETURN(sgalign::service::ServedModel served,
                           sgalign::service::LoadServedModel(selection, config));
  if (served.random_init) {
    spdlog::warn("sgalign-server: serving a {}{}", served.Describe(),
                 flags.model.empty() ? "; no trained model (models/sgalign-inv.safetensors, "
                                       "models/sgaligner.safetensors) was found: give --model FILE"
                                     : "");
  } else {
    spdlog::info("sgalign-server: serving {}", served.Describe());
  }
  return std::move(served.pipeline);
#else
  (void)flags;
  return sgalign::Unimplemented(
      "this build has no alignment pipeline; run a front end only with --workers 0");
#endif
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sgalign-server: the scene-graph alignment service (gRPC, REST, metrics, workers)"};
  ServerFlags flags;
  sgalign::service::AddServerFlags(app, &flags);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  spdlog::set_level(spdlog::level::from_str(flags.log_level));

  // SIGTERM / SIGINT are taken by WaitForShutdownSignal() below (service/shutdown_signal.h: a
  // handler, since a library may have started threads before main).
  if (sgalign::Status installed = sgalign::service::InstallShutdownSignals(); !installed.ok()) {
    spdlog::error("sgalign-server: {}", installed.ToString());
    return 1;
  }

  const char* env_tokens = std::getenv("SGALIGN_API_TOKENS");
  auto options = sgalign::service::ServerOptionsFromFlags(flags, env_tokens ? env_tokens : "");
  if (!options.ok()) {
    std::cerr << "sgalign-server: " << options.status().ToString() << "\n";
    return 2;
  }
  auto backend = MakeBackend(flags);
  if (!backend.ok()) {
    std::cerr << "sgalign-server: backend: " << backend.status().ToString() << "\n";
    return 1;
  }
  std::unique_ptr<sgalign::AlignmentPipeline> pipeline;
  if (options->worker_slots > 0) {
    auto made = MakePipeline(flags);
    if (!made.ok()) {
      std::cerr << "sgalign-server: pipeline: " << made.status().ToString() << "\n";
      return 1;
    }
    pipeline = std::move(made).value();
  }
  sgalign::service::AlignmentServer server(*backend, pipeline.get(), std::move(*options));
  if (auto started = server.Start(); !started.ok()) {
    std::cerr << "sgalign-server: " << started.ToString() << "\n";
    return 1;
  }
  if (!flags.port_file.empty()) {
    // Written whole under a temporary name, then renamed: a reader never sees half a file.
    const std::string tmp = flags.port_file + ".tmp";
    {
      std::ofstream out(tmp);
      out << "grpc " << server.grpc_port() << "\n";
      if (server.rest_port() > 0) out << "rest " << server.rest_port() << "\n";
      if (server.metrics_port() > 0) out << "metrics " << server.metrics_port() << "\n";
    }
    if (std::rename(tmp.c_str(), flags.port_file.c_str()) != 0) {
      std::cerr << "sgalign-server: cannot write --port-file " << flags.port_file << "\n";
      server.Shutdown(std::chrono::seconds(1));
      return 1;
    }
  }
  const int signal_number = sgalign::service::WaitForShutdownSignal();
  spdlog::info("sgalign-server: signal {}: shutting down", signal_number);
  server.Shutdown(std::chrono::seconds(5));
  if (backend->queue) backend->queue->Shutdown();
  return 0;
}

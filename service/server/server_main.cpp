// `sgalign-server`: the front end (gRPC + REST + metrics) and, by default, in-process workers
// over the embedded queue: one process serves everything. With --redis it shares a Redis
// backend with other front ends and `sgalign-worker` processes. Flags: server_flags.h and
// docs/service.md. SIGTERM or SIGINT shut it down gracefully.
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <pthread.h>
#include <spdlog/spdlog.h>

#include "service/backend.h"
#include "service/server/alignment_server.h"
#include "service/server/server_flags.h"
#include "sgalign/pipeline/pipeline.h"
#ifdef SGALIGN_HAVE_REDIS
#include "service/redis/redis_backend.h"
#endif

namespace {

using sgalign::StatusOr;
using sgalign::service::ServerFlags;
using sgalign::service::ServiceBackend;

StatusOr<ServiceBackend> MakeBackend(const ServerFlags& flags) {
  if (flags.redis.empty()) {
    sgalign::service::EmbeddedQueueOptions queue;
    queue.max_depth = flags.max_queue_depth;
    queue.visibility_timeout = std::chrono::seconds(flags.visibility_timeout_s);
    sgalign::service::EmbeddedStoreOptions store;
    store.result_ttl = std::chrono::seconds(flags.result_ttl_s);
    store.scene_ttl = std::chrono::seconds(flags.scene_ttl_s);
    return sgalign::service::NewEmbeddedBackend(queue, store);
  }
#ifdef SGALIGN_HAVE_REDIS
  sgalign::redis::RedisBackendOptions options;
  options.queue.max_depth = flags.max_queue_depth;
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
  if (flags.model.empty() || flags.vocab.empty()) {
    return sgalign::InvalidArgument(
        "in-process workers need --model and --vocab (or run a front end only: --workers 0)");
  }
  sgalign::PipelineConfig config;
  config.model_path = flags.model;
  config.vocabulary_path = flags.vocab;
  return sgalign::CreateAlignmentPipeline(config);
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

  // Signals are taken by sigwait() below; every thread started from here on inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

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
  int signal_number = 0;
  sigwait(&signals, &signal_number);
  spdlog::info("sgalign-server: signal {}: shutting down", signal_number);
  server.Shutdown(std::chrono::seconds(5));
  if (backend->queue) backend->queue->Shutdown();
  return 0;
}

#include "worker/worker_process.h"

#include <atomic>
#include <memory>

#include <prometheus/registry.h>
#include <spdlog/spdlog.h>

#include "service/listen_address.h"
#include "service/metrics/metrics_http_server.h"
#include "service/metrics/service_metrics.h"
#include "service/redis/redis_backend.h"
#include "service/shutdown_signal.h"
#include "service/worker/worker_loop.h"

namespace sgalign::worker {

int RunWorkerProcess(const WorkerSettings& settings, const PipelineFactory& make_pipeline) {
  if (Status installed = service::InstallShutdownSignals(); !installed.ok()) {
    spdlog::error("sgalign-worker: {}", installed.ToString());
    return 1;
  }

  auto pipeline = make_pipeline(settings.pipeline);
  if (!pipeline.ok()) {
    spdlog::error("sgalign-worker: pipeline: {}", pipeline.status().ToString());
    return 1;
  }
  const std::string endpoint = settings.backend.redis.endpoint.ToString();
  auto backend = redis::CreateRedisBackend(settings.backend);
  if (!backend.ok()) {
    spdlog::error("sgalign-worker: redis {}: {}", endpoint, backend.status().ToString());
    return 1;
  }

  auto registry = std::make_shared<prometheus::Registry>();
  service::ServiceMetrics metrics(*registry);
  metrics.SetBackendSources(backend->queue.get(), backend->scenes.get());
  // /metrics (the queue depth and scene store gauges sampled from Redis on each scrape),
  // /healthz (the process runs) and /readyz (its loop takes tasks and Redis answers).
  std::atomic<bool> taking_tasks{false};
  service::MetricsHttpServer http(*registry, &metrics, [&]() -> Status {
    if (!taking_tasks.load()) return Status(StatusCode::kUnavailable, "not taking tasks");
    return backend->queue->Stats().status();
  });
  if (settings.metrics_listen) {
    auto address = service::ParseListenAddress(*settings.metrics_listen);
    auto bound = address.ok() ? http.Start(*address) : StatusOr<int>(address.status());
    if (!bound.ok()) {
      spdlog::error("sgalign-worker: cannot serve metrics on {}: {}", *settings.metrics_listen,
                    bound.status().ToString());
      return 1;
    }
  }

  service::WorkerLoop loop(*backend, **pipeline, &metrics, settings.loop);
  if (Status started = loop.Start(); !started.ok()) {
    spdlog::error("sgalign-worker: {}", started.ToString());
    return 1;
  }
  taking_tasks = true;
  spdlog::info("sgalign-worker {}: {} task slots on redis {}, metrics {}", loop.worker_id(),
               settings.loop.parallel_tasks, endpoint,
               settings.metrics_listen ? "on " + *settings.metrics_listen : "off");

  const int signal_number = service::WaitForShutdownSignal();
  spdlog::info("sgalign-worker {}: signal {}: draining", loop.worker_id(), signal_number);
  taking_tasks = false;
  loop.Stop();
  backend->queue->Shutdown();
  http.Stop();
  metrics.SetBackendSources(nullptr, nullptr);
  spdlog::info("sgalign-worker {}: stopped after {} tasks", loop.worker_id(), loop.tasks_done());
  return 0;
}

}  // namespace sgalign::worker

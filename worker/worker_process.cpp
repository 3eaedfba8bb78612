#include "worker/worker_process.h"

#include <pthread.h>
#include <signal.h>

#include <exception>
#include <memory>

#include <prometheus/collectable.h>
#include <prometheus/exposer.h>
#include <prometheus/registry.h>
#include <spdlog/spdlog.h>

#include "service/metrics/service_metrics.h"
#include "service/redis/redis_backend.h"
#include "service/worker/worker_loop.h"

namespace sgalign::worker {
namespace {

// The registry as Prometheus scrapes it, with the sampled gauges (queue depth, scene store
// size) refreshed from Redis on each scrape.
class SampledRegistry final : public prometheus::Collectable {
 public:
  SampledRegistry(std::shared_ptr<prometheus::Registry> registry,
                  service::ServiceMetrics* metrics)
      : registry_(std::move(registry)), metrics_(metrics) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    metrics_->SampleBackend();
    return registry_->Collect();
  }

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  service::ServiceMetrics* metrics_;
};

}  // namespace

int RunWorkerProcess(const WorkerSettings& settings, const PipelineFactory& make_pipeline) {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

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
  auto scraped = std::make_shared<SampledRegistry>(registry, &metrics);
  std::unique_ptr<prometheus::Exposer> exposer;
  if (settings.metrics_listen) {
    try {
      exposer = std::make_unique<prometheus::Exposer>(*settings.metrics_listen);
    } catch (const std::exception& e) {
      spdlog::error("sgalign-worker: cannot serve metrics on {}: {}", *settings.metrics_listen,
                    e.what());
      return 1;
    }
    exposer->RegisterCollectable(scraped);
  }

  service::WorkerLoop loop(*backend, **pipeline, &metrics, settings.loop);
  if (Status started = loop.Start(); !started.ok()) {
    spdlog::error("sgalign-worker: {}", started.ToString());
    return 1;
  }
  spdlog::info("sgalign-worker {}: {} task slots on redis {}, metrics {}", loop.worker_id(),
               settings.loop.parallel_tasks, endpoint,
               settings.metrics_listen ? "on " + *settings.metrics_listen : "off");

  int signal_number = 0;
  sigwait(&signals, &signal_number);
  spdlog::info("sgalign-worker {}: signal {}: draining", loop.worker_id(), signal_number);
  loop.Stop();
  backend->queue->Shutdown();
  if (exposer) exposer->RemoveCollectable(scraped);
  metrics.SetBackendSources(nullptr, nullptr);
  spdlog::info("sgalign-worker {}: stopped after {} tasks", loop.worker_id(), loop.tasks_done());
  return 0;
}

}  // namespace sgalign::worker

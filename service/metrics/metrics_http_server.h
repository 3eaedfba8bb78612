// MetricsHttpServer: a small HTTP server for /metrics (Prometheus text format), /healthz (the
// process is alive) and /readyz (it can serve: `readiness` returns OK). The front end serves the
// same routes on its REST port as well; workers (sgalign-worker) run only this one.
//
// Thread-safety: Start() and Stop() from one thread; requests are served on the server's own
// threads. Ownership: the registry, the metrics (may be null) and whatever `readiness` uses are
// borrowed and must outlive the server.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <prometheus/registry.h>

#include "service/listen_address.h"
#include "service/metrics/service_metrics.h"
#include "sgalign/core/status.h"

namespace sgalign::service {

// The text exposition of `registry`, after metrics->SampleBackend() (when metrics is not null).
std::string RenderMetrics(prometheus::Registry& registry, ServiceMetrics* metrics);

class MetricsHttpServer {
 public:
  MetricsHttpServer(prometheus::Registry& registry, ServiceMetrics* metrics,
                    std::function<Status()> readiness);
  ~MetricsHttpServer();  // Stop()s
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  // Binds and starts serving on a thread of its own; returns the bound port (useful with port
  // 0). UNAVAILABLE if the address cannot be bound.
  StatusOr<int> Start(const ListenAddress& address);
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgalign::service

#include "service/metrics/metrics_http_server.h"

#include <thread>

#include <httplib.h>
#include <prometheus/text_serializer.h>

namespace sgalign::service {

std::string RenderMetrics(prometheus::Registry& registry, ServiceMetrics* metrics) {
  if (metrics != nullptr) metrics->SampleBackend();
  return prometheus::TextSerializer().Serialize(registry.Collect());
}

struct MetricsHttpServer::Impl {
  Impl(prometheus::Registry& r, ServiceMetrics* m, std::function<Status()> ready)
      : registry(r), metrics(m), readiness(std::move(ready)) {}
  prometheus::Registry& registry;
  ServiceMetrics* metrics;
  std::function<Status()> readiness;
  httplib::Server server;
  std::thread thread;
};

MetricsHttpServer::MetricsHttpServer(prometheus::Registry& registry, ServiceMetrics* metrics,
                                     std::function<Status()> readiness)
    : impl_(std::make_unique<Impl>(registry, metrics, std::move(readiness))) {
  Impl* impl = impl_.get();
  impl->server.Get("/metrics", [impl](const httplib::Request&, httplib::Response& res) {
    res.set_content(RenderMetrics(impl->registry, impl->metrics),
                    "text/plain; version=0.0.4; charset=utf-8");
  });
  impl->server.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("ok\n", "text/plain");
  });
  impl->server.Get("/readyz", [impl](const httplib::Request&, httplib::Response& res) {
    const Status ready = impl->readiness ? impl->readiness() : Status::Ok();
    res.status = ready.ok() ? 200 : 503;
    res.set_content(ready.ok() ? "ready\n" : ready.ToString() + "\n", "text/plain");
  });
  // Plain-text errors that echo nothing of the request (its path may be any bytes).
  impl->server.set_error_handler([](const httplib::Request&, httplib::Response& res) noexcept {
    if (!res.body.empty()) return;
    try {
      res.set_content(res.status == 404 ? "not found\n" : "bad request\n", "text/plain");
    } catch (...) {
    }
  });
  impl->server.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr) noexcept {
        res.status = 500;
        try {
          res.set_content("internal error\n", "text/plain");
        } catch (...) {
        }
      });
}

MetricsHttpServer::~MetricsHttpServer() { Stop(); }

StatusOr<int> MetricsHttpServer::Start(const ListenAddress& address) {
  int port = address.port;
  if (port == 0) {
    port = impl_->server.bind_to_any_port(address.host);
    if (port <= 0) return IoError("cannot bind the metrics server to {}", address.ToString());
  } else if (!impl_->server.bind_to_port(address.host, port)) {
    return IoError("cannot bind the metrics server to {}", address.ToString());
  }
  impl_->thread = std::thread([impl = impl_.get()] { impl->server.listen_after_bind(); });
  return port;
}

void MetricsHttpServer::Stop() {
  if (!impl_->thread.joinable()) return;
  impl_->server.stop();
  impl_->thread.join();
}

}  // namespace sgalign::service

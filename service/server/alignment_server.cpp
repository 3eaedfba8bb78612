#include "service/server/alignment_server.h"

#include <atomic>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <spdlog/spdlog.h>

#include "service/grpc/grpc_service.h"
#include "service/metrics/metrics_http_server.h"
#include "service/metrics/service_metrics.h"
#include "service/rest/rest_gateway.h"

namespace sgalign::service {
namespace {

constexpr const char* kServiceName = "sgalign.v1.SceneAlignment";

StatusOr<std::string> ReadFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument("cannot read the {} file {}", what, path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

StatusOr<std::shared_ptr<grpc::ServerCredentials>> GrpcCredentials(const TlsFiles& tls) {
  if (!tls.enabled()) return grpc::InsecureServerCredentials();
  if (tls.cert_file.empty() || tls.key_file.empty()) {
    return InvalidArgument("TLS needs both a certificate and a key file");
  }
  grpc::SslServerCredentialsOptions options;
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  SGALIGN_ASSIGN_OR_RETURN(pair.private_key, ReadFile(tls.key_file, "TLS key"));
  SGALIGN_ASSIGN_OR_RETURN(pair.cert_chain, ReadFile(tls.cert_file, "TLS certificate"));
  options.pem_key_cert_pairs.push_back(std::move(pair));
  if (!tls.client_ca_file.empty()) {
    SGALIGN_ASSIGN_OR_RETURN(options.pem_root_certs, ReadFile(tls.client_ca_file, "client CA"));
    options.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(options);
}

}  // namespace

struct AlignmentServer::Impl {
  Impl(ServiceBackend& b, const AlignmentPipeline* p, AlignmentServerOptions o)
      : backend(b),
        pipeline(p),
        options(std::move(o)),
        metrics(registry),
        api(backend, &metrics, options.api),
        grpc_service(api, options.auth, &metrics) {
    metrics.SetBackendSources(backend.queue.get(), backend.scenes.get());
  }

  ServiceBackend& backend;
  const AlignmentPipeline* pipeline;
  AlignmentServerOptions options;
  prometheus::Registry registry;
  ServiceMetrics metrics;
  AlignmentApi api;
  SceneAlignmentGrpcService grpc_service;
  std::unique_ptr<grpc::Server> grpc_server;
  std::unique_ptr<RestGateway> rest;
  std::unique_ptr<MetricsHttpServer> metrics_server;
  std::unique_ptr<WorkerLoop> workers;
  int grpc_port = 0;
  int rest_port = 0;
  int metrics_port = 0;
  std::atomic<bool> serving{false};
  bool shut_down = false;
  // The orphan sweep thread (ApiOptions::orphan_sweep_interval).
  std::thread sweeper;
  std::mutex sweeper_mu;
  std::condition_variable sweeper_cv;
  bool sweeper_stop = false;  // guarded by sweeper_mu

  void RunSweeper() {
    const auto interval = options.api.orphan_sweep_interval;
    std::unique_lock lock(sweeper_mu);
    while (!sweeper_cv.wait_for(lock, interval, [&] { return sweeper_stop; })) {
      lock.unlock();
      auto swept = api.SweepOrphanJobs();
      if (!swept.ok()) {
        spdlog::warn("orphan job sweep: {}", swept.status().ToString());
      } else {
        for (const std::string& id : *swept) {
          spdlog::warn("job {} was queued without a task: enqueued it again", id);
        }
      }
      auto kept = api.KeepScenesOfUnfinishedJobsAlive();
      if (!kept.ok()) {
        spdlog::warn("keeping the scenes of unfinished jobs: {}", kept.status().ToString());
      } else if (kept->missing > 0) {
        spdlog::warn("{} scenes referenced by unfinished jobs are no longer stored", kept->missing);
      }
      lock.lock();
    }
  }
};

AlignmentServer::AlignmentServer(ServiceBackend& backend, const AlignmentPipeline* pipeline,
                                 AlignmentServerOptions options)
    : impl_(std::make_unique<Impl>(backend, pipeline, std::move(options))) {}

AlignmentServer::~AlignmentServer() { Shutdown(std::chrono::milliseconds(0)); }

Status AlignmentServer::Start() {
  Impl& s = *impl_;
  if (s.options.worker_slots > 0 && s.pipeline == nullptr) {
    return InvalidArgument("{} worker slots asked for, but there is no alignment pipeline",
                           s.options.worker_slots);
  }
  SGALIGN_ASSIGN_OR_RETURN(auto credentials, GrpcCredentials(s.options.tls));

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(s.options.grpc.ToString(), credentials, &s.grpc_port);
  const int max_bytes =
      static_cast<int>(std::min<std::size_t>(s.options.api.limits.max_message_bytes, INT32_MAX));
  grpc::ResourceQuota quota("sgalign-server");
  quota.Resize(s.options.grpc_memory_quota_bytes);
  quota.SetMaxThreads(s.options.grpc_max_threads);
  builder.SetResourceQuota(quota);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS,
                             s.options.grpc_max_concurrent_streams);
  builder.SetMaxReceiveMessageSize(max_bytes);
  builder.SetMaxSendMessageSize(max_bytes);
  builder.RegisterService(&s.grpc_service);
  s.grpc_server = builder.BuildAndStart();
  if (s.grpc_server == nullptr || s.grpc_port == 0) {
    s.grpc_server.reset();
    return IoError("cannot listen for gRPC on {}", s.options.grpc.ToString());
  }

  auto readiness = [this] { return Ready(); };
  if (s.options.rest) {
    RestOptions rest_options;
    rest_options.tls_cert_file = s.options.tls.cert_file;
    rest_options.tls_key_file = s.options.tls.key_file;
    rest_options.threads = s.options.rest_threads;
    rest_options.max_queued_connections = s.options.rest_max_queued_connections;
    rest_options.viewer_dir = s.options.viewer_dir;
    s.rest = std::make_unique<RestGateway>(s.api, s.options.auth, &s.metrics, s.registry, readiness,
                                           rest_options);
    SGALIGN_ASSIGN_OR_RETURN(s.rest_port, s.rest->Start(*s.options.rest));
    if (s.options.viewer_dir.empty()) {
      spdlog::info(
          "sgalign-server: no map viewer (none found, or --viewer-dir off); /viewer "
          "answers 404");
    } else {
      spdlog::info("sgalign-server: map viewer at /viewer, files from {}", s.options.viewer_dir);
    }
  }
  if (s.options.metrics) {
    s.metrics_server = std::make_unique<MetricsHttpServer>(s.registry, &s.metrics, readiness);
    SGALIGN_ASSIGN_OR_RETURN(s.metrics_port, s.metrics_server->Start(*s.options.metrics));
  }
  if (s.options.worker_slots > 0) {
    WorkerOptions worker = s.options.worker;
    worker.parallel_tasks = s.options.worker_slots;
    s.workers = std::make_unique<WorkerLoop>(s.backend, *s.pipeline, &s.metrics, worker);
    SGALIGN_RETURN_IF_ERROR(s.workers->Start());
  }
  if (s.options.api.orphan_sweep_interval.count() > 0) {
    s.sweeper = std::thread([&s] { s.RunSweeper(); });
  }
  s.grpc_server->GetHealthCheckService()->SetServingStatus(true);
  s.grpc_server->GetHealthCheckService()->SetServingStatus(kServiceName, true);
  s.serving = true;
  spdlog::info("sgalign-server: gRPC on {}:{}{}{}{}", s.options.grpc.host, s.grpc_port,
               s.rest ? fmt::format(", REST on {}:{}", s.options.rest->host, s.rest_port) : "",
               s.metrics_server
                   ? fmt::format(", metrics on {}:{}", s.options.metrics->host, s.metrics_port)
                   : "",
               s.options.auth.enabled() ? ", bearer tokens required" : "");
  return Status::Ok();
}

void AlignmentServer::Shutdown(std::chrono::milliseconds grace) {
  Impl& s = *impl_;
  if (s.shut_down) return;
  s.shut_down = true;
  s.serving = false;
  if (s.grpc_server) {
    s.grpc_server->GetHealthCheckService()->SetServingStatus(false);
    s.grpc_server->GetHealthCheckService()->SetServingStatus(kServiceName, false);
  }
  // Submits end first: a job accepted now would wait for workers that are stopping.
  s.api.StopAcceptingJobs();
  if (s.sweeper.joinable()) {
    {
      std::lock_guard lock(s.sweeper_mu);
      s.sweeper_stop = true;
    }
    s.sweeper_cv.notify_all();
    s.sweeper.join();
  }
  if (s.workers) s.workers->Stop();
  if (s.grpc_server) {
    s.grpc_server->Shutdown(std::chrono::system_clock::now() + grace);
    s.grpc_server->Wait();
  }
  if (s.rest) s.rest->Stop();
  if (s.metrics_server) s.metrics_server->Stop();
  s.api.watcher().Stop();
}

int AlignmentServer::grpc_port() const { return impl_->grpc_port; }
int AlignmentServer::rest_port() const { return impl_->rest_port; }
int AlignmentServer::metrics_port() const { return impl_->metrics_port; }
prometheus::Registry& AlignmentServer::registry() { return impl_->registry; }
AlignmentApi& AlignmentServer::api() { return impl_->api; }

Status AlignmentServer::Ready() {
  if (!impl_->serving)
    return Status(StatusCode::kUnavailable, "not serving (starting or stopping)");
  return impl_->api.CheckBackend();
}

}  // namespace sgalign::service

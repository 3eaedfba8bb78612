// AlignmentServer: one front-end process. It serves sgalign.v1.SceneAlignment over gRPC (with
// standard health checking and server reflection), the REST/JSON facade, /metrics, /healthz and
// /readyz, and — when given a pipeline and worker slots — runs a WorkerLoop in-process (the
// embedded deployment: one process, no external server). `sgalign-server` is this class plus
// flag parsing (server_config.h); tests run it in-process on free ports.
//
// Shutdown (SIGTERM in sgalign-server): Shutdown() marks the server not ready (health
// NOT_SERVING, /readyz 503), refuses further submits (UNAVAILABLE), then stops the workers taking
// tasks and lets in-flight tasks finish or
// hands them back (WorkerLoop::Stop), then stops the gRPC server (open calls get until `grace`)
// and the HTTP servers.
//
// Thread-safety: Start() and Shutdown() from one controlling thread. Ownership: the backend and
// the pipeline are borrowed and must outlive the server.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include <prometheus/registry.h>

#include "service/api/alignment_api.h"
#include "service/api/token_auth.h"
#include "service/backend.h"
#include "service/listen_address.h"
#include "service/worker/worker_loop.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign::service {

struct TlsFiles {
  std::string cert_file;       // PEM certificate chain; set with key_file to enable TLS
  std::string key_file;        // PEM private key
  std::string client_ca_file;  // optional: require client certificates signed by this CA (gRPC)
  bool enabled() const { return !cert_file.empty() || !key_file.empty(); }
};

struct AlignmentServerOptions {
  ListenAddress grpc{"127.0.0.1", 50051};
  std::optional<ListenAddress> rest = ListenAddress{"127.0.0.1", 8080};
  std::optional<ListenAddress> metrics;  // a separate /metrics server; REST serves it too
  int worker_slots = 0;                  // in-process worker task slots; 0 = no workers
  WorkerOptions worker;
  ApiOptions api;
  TokenAuthenticator auth;
  TlsFiles tls;
  int rest_threads = 32;
  int rest_max_queued_connections = 1024;  // RestOptions::max_queued_connections
  std::string viewer_dir;  // the map viewer's files (RestOptions::viewer_dir); empty: none
  // gRPC transport limits: HTTP/2 streams one connection may have open at once, and the memory
  // and threads the server's resource quota allows in all.
  int grpc_max_concurrent_streams = 256;
  std::size_t grpc_memory_quota_bytes = std::size_t{2} << 30;
  int grpc_max_threads = 256;
};

class AlignmentServer {
 public:
  // `pipeline` may be null when worker_slots is 0 (a front end for a Redis deployment).
  AlignmentServer(ServiceBackend& backend, const AlignmentPipeline* pipeline,
                  AlignmentServerOptions options);
  ~AlignmentServer();  // Shutdown()s
  AlignmentServer(const AlignmentServer&) = delete;
  AlignmentServer& operator=(const AlignmentServer&) = delete;

  // Binds every listener and starts serving. UNAVAILABLE if an address cannot be bound,
  // INVALID_ARGUMENT for unreadable TLS files or workers without a pipeline.
  Status Start();
  void Shutdown(std::chrono::milliseconds grace = std::chrono::seconds(5));

  // The bound ports (the real ones when the options said port 0); 0 when not serving.
  int grpc_port() const;
  int rest_port() const;
  int metrics_port() const;

  prometheus::Registry& registry();
  AlignmentApi& api();
  // Readiness: serving, not shutting down, backend reachable.
  Status Ready();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgalign::service

// The REST/JSON facade of AlignmentApi (the same handlers as gRPC), on cpp-httplib, with the
// proto JSON mapping (google::protobuf::util::JsonStringToMessage / MessageToJsonString):
//
//   POST /v1/scenes                    UploadSceneRequest      -> UploadSceneResponse
//   GET  /v1/scenes/{scene_ref}        ?include_scene=true     -> GetSceneResponse
//   POST /v1/jobs                      SubmitJobRequest        -> Job
//   GET  /v1/jobs                      ?state=&kind=&page_size=&page_token= -> ListJobsResponse
//   GET  /v1/jobs/{job_id}                                     -> Job
//   GET  /v1/jobs/{job_id}:wait        ?timeout=30s            -> Job   (also POST)
//   POST /v1/jobs/{job_id}:cancel                              -> Job
//   POST /v1/align | /v1/overlap | /v1/register   AlignJob | OverlapJob | RegisterJob
//   POST /v1/changes                              ChangesJob
//                                      ?timeout=120s           -> the result message
//   GET  /metrics  /healthz  /readyz   (no authentication)
//   GET  /viewer  /viewer/{file}       the map viewer's page and assets (no authentication: the
//                                      page sends the user's token with its /v1/ calls;
//                                      viewer_files.h)
//
// Errors: the HTTP status of the gRPC code (400, 401, 404, 409, 413, 429, 503, 504, ...) and a
// body {"code": <gRPC code>, "status": "<CODE_NAME>", "message": "..."}. Unknown JSON fields
// are rejected (INVALID_ARGUMENT), so a misspelt option never passes silently.
//
// Overload: every request gets an answer. Accepted connections wait for one of `threads` threads
// (RestConnectionQueue); past `max_queued_connections` waiting, an API request is answered 503
// UNAVAILABLE without being served, and a full queue of jobs answers 429 RESOURCE_EXHAUSTED.
//
// Thread-safety: requests are served on the server's thread pool; blocking waits hold one pool
// thread each (`threads` bounds them). Ownership: everything passed in is borrowed and must
// outlive the gateway.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <google/protobuf/message.h>
#include <prometheus/registry.h>

#include "service/api/alignment_api.h"
#include "service/api/token_auth.h"
#include "service/listen_address.h"
#include "service/metrics/service_metrics.h"

namespace sgalign::service {

struct RestOptions {
  std::string tls_cert_file;  // PEM; both set = HTTPS
  std::string tls_key_file;
  int threads = 32;
  // Connections the kernel holds for the gateway before it accepts them (capped by
  // net.core.somaxconn). httplib's own listen() asks for 5, too few for a burst of clients.
  int listen_backlog = 4096;
  // Accepted connections allowed to wait for a thread; one that finds more waiting is answered
  // 503 UNAVAILABLE at once (JSON, `Connection: close`), before its body is read.
  int max_queued_connections = 1024;
  // The map viewer's folder (viewer_files.h), read once by Start(); empty: no viewer (/viewer
  // answers 404 saying so).
  std::string viewer_dir;
};

// The HTTP status for a gRPC code (Google's standard mapping).
int HttpStatusOf(StatusCode code);

// Reads a request body as every API route does: the proto JSON mapping into `message`, unknown
// fields refused; INVALID_ARGUMENT naming the message type when the body does not parse. An
// empty body leaves every field at its default.
Status ParseRequestJson(std::string_view body, google::protobuf::Message* message);

class RestGateway {
 public:
  RestGateway(AlignmentApi& api, const TokenAuthenticator& auth, ServiceMetrics* metrics,
              prometheus::Registry& registry, std::function<Status()> readiness,
              RestOptions options);
  ~RestGateway();  // Stop()s
  RestGateway(const RestGateway&) = delete;
  RestGateway& operator=(const RestGateway&) = delete;

  // Binds and serves on a thread of its own; returns the bound port. The viewer folder's errors
  // (viewer_files.h) before anything is bound.
  StatusOr<int> Start(const ListenAddress& address);
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgalign::service

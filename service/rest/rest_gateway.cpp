#include "service/rest/rest_gateway.h"

#include <sys/socket.h>

#include <atomic>
#include <optional>
#include <thread>

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/time_util.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "service/api/job_codec.h"
#include "service/metrics/metrics_http_server.h"
#include "service/rest/rest_connection_queue.h"
#include "service/rest/viewer_files.h"

namespace sgalign::service {
namespace {

using SteadyTime = std::chrono::steady_clock::time_point;

// httplib compresses a body whose type is exactly "application/json" or starts with "text/"
// whenever the client accepts it, and prefers brotli at its slowest quality: about a second a
// megabyte here, so a browser (which always accepts br) waited 8 s for one scene's points that
// take 0.2 s uncompressed. Types with a parameter ("; charset=utf-8", which JSON always is)
// are sent as they are.
constexpr const char* kJsonType = "application/json; charset=utf-8";

// Renders any error as its JSON body. Never throws: the message may carry request bytes (a path,
// an id, a header) that are not UTF-8; they are replaced with U+FFFD rather than rejected.
void WriteError(const Status& status, httplib::Response* res) noexcept {
  res->status = HttpStatusOf(status.code());
  try {
    nlohmann::json body = {{"code", static_cast<int>(status.code())},
                           {"status", std::string(StatusCodeName(status.code()))},
                           {"message", status.message()}};
    res->set_content(body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                     kJsonType);
  } catch (...) {  // allocation failure: a fixed body
    res->body = "{\"code\":13,\"status\":\"INTERNAL\",\"message\":\"error\"}\n";
  }
}

void WriteMessage(const google::protobuf::Message& message, httplib::Response* res) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  std::string json;
  auto s = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!s.ok()) {
    WriteError(Internal("cannot render the response as JSON: {}", s.ToString()), res);
    return;
  }
  res->status = 200;
  res->set_content(json + "\n", kJsonType);
}

Status ParseBody(const httplib::Request& req, google::protobuf::Message* message) {
  return ParseRequestJson(req.body, message);
}

StatusOr<std::optional<std::chrono::nanoseconds>> TimeoutParam(const httplib::Request& req) {
  if (!req.has_param("timeout")) return std::optional<std::chrono::nanoseconds>{};
  google::protobuf::Duration d;
  const std::string text = req.get_param_value("timeout");
  if (!google::protobuf::util::TimeUtil::FromString(text, &d) || d.seconds() < 0 || d.nanos() < 0) {
    return InvalidArgument("timeout '{}' is not a duration like 30s or 0.5s", text);
  }
  return std::optional<std::chrono::nanoseconds>(
      google::protobuf::util::TimeUtil::DurationToNanoseconds(d));
}

}  // namespace

Status ParseRequestJson(std::string_view body, google::protobuf::Message* message) {
  if (body.empty()) return Status::Ok();  // all fields default
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  auto s = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(body.data(), body.size()), message, options);
  if (!s.ok()) {
    return InvalidArgument("the request body is not a valid {} in JSON: {}",
                           message->GetDescriptor()->name(), std::string(s.message()));
  }
  return Status::Ok();
}

int HttpStatusOf(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return 200;
    case StatusCode::kCancelled:
      return 499;
    case StatusCode::kInvalidArgument:
    case StatusCode::kFailedPrecondition:
    case StatusCode::kOutOfRange:
      return 400;
    case StatusCode::kUnauthenticated:
      return 401;
    case StatusCode::kPermissionDenied:
      return 403;
    case StatusCode::kNotFound:
      return 404;
    case StatusCode::kAlreadyExists:
    case StatusCode::kAborted:
      return 409;
    case StatusCode::kResourceExhausted:
      return 429;
    case StatusCode::kUnimplemented:
      return 501;
    case StatusCode::kUnavailable:
      return 503;
    case StatusCode::kDeadlineExceeded:
      return 504;
    case StatusCode::kUnknown:
    case StatusCode::kInternal:
    case StatusCode::kDataLoss:
      return 500;
  }
  return 500;
}

struct RestGateway::Impl {
  Impl(AlignmentApi& a, const TokenAuthenticator& t, ServiceMetrics* m, prometheus::Registry& r,
       std::function<Status()> ready, RestOptions o)
      : api(a),
        auth(t),
        metrics(m),
        registry(r),
        readiness(std::move(ready)),
        options(std::move(o)) {}
  AlignmentApi& api;
  const TokenAuthenticator& auth;
  ServiceMetrics* metrics;
  prometheus::Registry& registry;
  std::function<Status()> readiness;
  RestOptions options;
  std::unique_ptr<httplib::Server> server;
  std::thread thread;
  std::optional<ViewerFiles> viewer;  // set by Start() when options.viewer_dir is

  // The tenant of the request's bearer token (exactly one Authorization header).
  StatusOr<std::string> Authenticate(const httplib::Request& req) const {
    if (req.get_header_value_count("Authorization") > 1) {
      return Status(StatusCode::kUnauthenticated, "more than one Authorization header");
    }
    return auth.Check(req.get_header_value("Authorization"));
  }

  // The API routes need a token; /healthz, /readyz and /metrics do not.
  static bool NeedsToken(const httplib::Request& req) { return req.path.rfind("/v1/", 0) == 0; }

  // Authenticates, runs `handler` for the token's tenant, counts the request as `rpc` with its
  // gRPC code.
  // No exception leaves it: one thrown by the handler (or by anything it calls) answers
  // INTERNAL with the exception's message, as the job API would.
  void Serve(const char* rpc, const httplib::Request& req, httplib::Response& res,
             const std::function<Status(const std::string&, httplib::Response*)>& handler) {
    const auto start = std::chrono::steady_clock::now();
    StatusOr<std::string> tenant = Authenticate(req);
    Status status = tenant.status();
    if (status.ok()) {
      try {
        status = handler(*tenant, &res);
      } catch (...) {
        status = Internal("the request could not be handled: {}",
                          ExceptionMessage(std::current_exception()));
      }
    }
    if (!status.ok()) WriteError(status, &res);
    if (metrics != nullptr) {
      metrics->Request(
          std::string("rest.") + rpc, StatusCodeName(status.code()),
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
  }

  template <typename Request, typename Call>
  void Json(const char* rpc, const httplib::Request& req, httplib::Response& res, Call call) {
    Serve(rpc, req, res, [&](const std::string& tenant, httplib::Response* out) -> Status {
      Request request;
      SGALIGN_RETURN_IF_ERROR(ParseBody(req, &request));
      auto response = call(tenant, request);
      if (!response.ok()) return response.status();
      WriteMessage(*response, out);
      return Status::Ok();
    });
  }

  // A synchronous call: `pick` takes the typed result out of the JobResult.
  template <typename Request, typename Pick>
  void Sync(const char* rpc, const httplib::Request& req, httplib::Response& res,
            void (v1::JobSpec::*set)(Request*), Pick pick) {
    Serve(rpc, req, res, [&](const std::string& tenant, httplib::Response* out) -> Status {
      auto* request = new Request();
      v1::JobSpec spec;
      (spec.*set)(request);  // spec owns it now
      SGALIGN_RETURN_IF_ERROR(ParseBody(req, request));
      SGALIGN_ASSIGN_OR_RETURN(auto timeout, TimeoutParam(req));
      std::optional<SteadyTime> deadline;
      if (timeout)
        deadline = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(*timeout);
      SGALIGN_ASSIGN_OR_RETURN(v1::JobResult result,
                               api.CallBlocking(tenant, std::move(spec), deadline));
      WriteMessage(pick(result), out);
      return Status::Ok();
    });
  }

  void ServeViewerFile(const std::string& name, httplib::Response* res) const {
    if (!viewer) {
      WriteError(NotFound("the map viewer is not installed on this server (build the target "
                          "sgalign_viewer, or give --viewer-dir)"),
                 res);
      return;
    }
    const ViewerFile* file = viewer->Find(name);
    if (file == nullptr) {
      WriteError(NotFound("the map viewer has no file '{}'", name), res);
      return;
    }
    res->status = 200;
    res->set_content(file->content, file->content_type);
    res->set_header("Cache-Control", "no-cache");
    res->set_header("X-Content-Type-Options", "nosniff");
    res->set_header("Content-Security-Policy",
                    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' "
                    "data:; connect-src 'self'; base-uri 'none'; form-action 'none'; "
                    "frame-ancestors 'none'");
  }

  void AddRoutes() {
    httplib::Server& s = *server;
    s.Post("/v1/scenes", [this](const httplib::Request& req, httplib::Response& res) {
      Json<v1::UploadSceneRequest>(
          "UploadScene", req, res,
          [this](const std::string& t, const auto& r) { return api.UploadScene(t, r); });
    });
    s.Get(R"(/v1/scenes/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
      Serve("GetScene", req, res, [&](const std::string& tenant, httplib::Response* out) -> Status {
        v1::GetSceneRequest request;
        request.set_scene_ref(req.matches[1]);
        request.set_include_scene(req.get_param_value("include_scene") == "true");
        SGALIGN_ASSIGN_OR_RETURN(auto response, api.GetScene(tenant, request));
        WriteMessage(response, out);
        return Status::Ok();
      });
    });
    s.Post("/v1/jobs", [this](const httplib::Request& req, httplib::Response& res) {
      Json<v1::SubmitJobRequest>(
          "SubmitJob", req, res,
          [this](const std::string& t, const auto& r) { return api.SubmitJob(t, r); });
    });
    s.Get("/v1/jobs", [this](const httplib::Request& req, httplib::Response& res) {
      Serve("ListJobs", req, res, [&](const std::string& tenant, httplib::Response* out) -> Status {
        v1::ListJobsRequest request;
        if (req.has_param("state")) {
          const std::string name = req.get_param_value("state");
          v1::JobState state;
          if (auto short_name = JobStateFromName(name)) {
            request.set_state(JobStateToProto(*short_name));
          } else if (v1::JobState_Parse(name, &state)) {
            request.set_state(state);
          } else {
            return InvalidArgument("state '{}' is not a job state", name);
          }
        }
        if (req.has_param("kind")) {
          const std::string name = req.get_param_value("kind");
          v1::JobKind kind;
          if (auto short_name = JobKindFromName(name)) {
            request.set_kind(JobKindToProto(*short_name));
          } else if (v1::JobKind_Parse(name, &kind)) {
            request.set_kind(kind);
          } else {
            return InvalidArgument("kind '{}' is not a job kind", name);
          }
        }
        if (req.has_param("page_size")) {
          try {
            request.set_page_size(std::stoi(req.get_param_value("page_size")));
          } catch (...) {
            return InvalidArgument("page_size '{}' is not a number",
                                   req.get_param_value("page_size"));
          }
        }
        request.set_page_token(req.get_param_value("page_token"));
        SGALIGN_ASSIGN_OR_RETURN(auto response, api.ListJobs(tenant, request));
        WriteMessage(response, out);
        return Status::Ok();
      });
    });
    s.Get(R"(/v1/jobs/([^/:]+))", [this](const httplib::Request& req, httplib::Response& res) {
      Serve("GetJob", req, res, [&](const std::string& tenant, httplib::Response* out) -> Status {
        v1::GetJobRequest request;
        request.set_job_id(req.matches[1]);
        SGALIGN_ASSIGN_OR_RETURN(auto response, api.GetJob(tenant, request));
        WriteMessage(response, out);
        return Status::Ok();
      });
    });
    auto wait = [this](const httplib::Request& req, httplib::Response& res) {
      Serve("WaitJob", req, res, [&](const std::string& tenant, httplib::Response* out) -> Status {
        v1::WaitJobRequest request;
        request.set_job_id(req.matches[1]);
        SGALIGN_ASSIGN_OR_RETURN(auto timeout, TimeoutParam(req));
        if (timeout) {
          *request.mutable_timeout() =
              google::protobuf::util::TimeUtil::NanosecondsToDuration(timeout->count());
        }
        SGALIGN_ASSIGN_OR_RETURN(auto response, api.WaitJobBlocking(tenant, request, std::nullopt));
        WriteMessage(response, out);
        return Status::Ok();
      });
    };
    s.Get(R"(/v1/jobs/([^/:]+):wait)", wait);
    s.Post(R"(/v1/jobs/([^/:]+):wait)", wait);
    s.Post(R"(/v1/jobs/([^/:]+):cancel)",
           [this](const httplib::Request& req, httplib::Response& res) {
             Serve("CancelJob", req, res,
                   [&](const std::string& tenant, httplib::Response* out) -> Status {
                     v1::CancelJobRequest request;
                     request.set_job_id(req.matches[1]);
                     SGALIGN_ASSIGN_OR_RETURN(auto response, api.CancelJob(tenant, request));
                     WriteMessage(response, out);
                     return Status::Ok();
                   });
           });
    s.Post("/v1/align", [this](const httplib::Request& req, httplib::Response& res) {
      Sync<v1::AlignJob>(
          "Align", req, res, &v1::JobSpec::set_allocated_align,
          [](v1::JobResult& r) -> const google::protobuf::Message& { return r.align(); });
    });
    s.Post("/v1/overlap", [this](const httplib::Request& req, httplib::Response& res) {
      Sync<v1::OverlapJob>(
          "CheckOverlap", req, res, &v1::JobSpec::set_allocated_overlap,
          [](v1::JobResult& r) -> const google::protobuf::Message& { return r.overlap(); });
    });
    s.Post("/v1/register", [this](const httplib::Request& req, httplib::Response& res) {
      Sync<v1::RegisterJob>(
          "Register", req, res, &v1::JobSpec::set_allocated_registration,
          [](v1::JobResult& r) -> const google::protobuf::Message& { return r.registration(); });
    });
    s.Post("/v1/localize", [this](const httplib::Request& req, httplib::Response& res) {
      Sync<v1::LocalizeJob>(
          "Localize", req, res, &v1::JobSpec::set_allocated_localize,
          [](v1::JobResult& r) -> const google::protobuf::Message& { return r.localize(); });
    });
    s.Post("/v1/changes", [this](const httplib::Request& req, httplib::Response& res) {
      Sync<v1::ChangesJob>(
          "DetectChanges", req, res, &v1::JobSpec::set_allocated_changes,
          [](v1::JobResult& r) -> const google::protobuf::Message& { return r.changes(); });
    });
    // The map viewer: static files, open like /healthz (the page asks for the token and sends
    // it with its /v1/ calls). Its own policy keeps it to this origin: no script, style or
    // connection elsewhere.
    s.Get("/viewer", [this](const httplib::Request&, httplib::Response& res) {
      ServeViewerFile("index.html", &res);
    });
    s.Get(R"(/viewer/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
      ServeViewerFile(req.matches[1], &res);
    });
    s.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(RenderMetrics(registry, metrics), "text/plain; version=0.0.4; charset=utf-8");
    });
    s.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
      res.set_content("ok\n", "text/plain");
    });
    s.Get("/readyz", [this](const httplib::Request&, httplib::Response& res) {
      const Status ready = readiness ? readiness() : Status::Ok();
      res.status = ready.ok() ? 200 : 503;
      res.set_content(ready.ok() ? "ready\n" : ready.ToString() + "\n", "text/plain");
    });
    // httplib calls the error handler outside its own try/catch (while writing the response),
    // so nothing in it may throw: an exception here would end the process.
    s.set_error_handler([](const httplib::Request& req, httplib::Response& res) noexcept {
      if (!res.body.empty()) return;  // a handler already wrote its error
      const int http_status = res.status;
      try {
        switch (http_status) {
          case 404:
            WriteError(NotFound("no route {} {}", req.method, req.path), &res);
            break;
          case 413:
            WriteError(ResourceExhausted("the request body exceeds the size limit"), &res);
            break;
          case 414:
            WriteError(InvalidArgument("the request URI is too long"), &res);
            break;
          case 400:
            WriteError(InvalidArgument("the request is not valid HTTP"), &res);
            break;
          default:
            WriteError(
                Status(http_status >= 500 ? StatusCode::kInternal : StatusCode::kInvalidArgument,
                       fmt::format("HTTP {}", http_status)),
                &res);
            break;
        }
      } catch (...) {
        WriteError(Internal("the request could not be handled"), &res);
      }
      res.status = http_status;  // keep httplib's own status (405, 414, 416, ...)
    });
    // Authentication before the body is read: httplib runs the pre-routing handler after the
    // headers and before it reads any content, and asks the expect handler before it answers
    // "100 Continue". An unauthenticated request therefore costs its headers only.
    s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      // httplib cuts every routed response to the request's Range header (two ranges make a
      // multipart body), JSON errors and API replies included: a client sent `Range: bytes=0-1`
      // got `{"` with status 400. No route serves byte ranges, so they are dropped here, before
      // any handler runs. (httplib passes its own non-const Request as const.)
      const_cast<httplib::Request&>(req).ranges.clear();
      if (!NeedsToken(req)) return httplib::Server::HandlerResponse::Unhandled;
      if (RestConnectionQueue::ConnectionIsOverloaded()) {
        WriteError(Status(StatusCode::kUnavailable,
                          "the REST front end is overloaded: too many connections wait; retry"),
                   &res);
        res.set_header("Connection", "close");
        res.set_header("Retry-After", "1");
        if (metrics != nullptr) metrics->Request("rest.overloaded", "UNAVAILABLE", 0.0);
        return httplib::Server::HandlerResponse::Handled;
      }
      const Status status = Authenticate(req).status();
      if (status.ok()) return httplib::Server::HandlerResponse::Unhandled;
      WriteError(status, &res);
      res.set_header("Connection", "close");
      if (metrics != nullptr) metrics->Request("rest.unauthenticated", "UNAUTHENTICATED", 0.0);
      return httplib::Server::HandlerResponse::Handled;
    });
    s.set_expect_100_continue_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!NeedsToken(req)) return 100;
      const Status status = Authenticate(req).status();
      if (status.ok()) return 100;
      WriteError(status, &res);
      return res.status;
    });
    s.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr error) noexcept {
          std::string what;
          try {
            what = ExceptionMessage(error);
          } catch (...) {
          }
          WriteError(Internal("the request could not be handled: {}", what), &res);
        });
  }
};

RestGateway::RestGateway(AlignmentApi& api, const TokenAuthenticator& auth, ServiceMetrics* metrics,
                         prometheus::Registry& registry, std::function<Status()> readiness,
                         RestOptions options)
    : impl_(std::make_unique<Impl>(api, auth, metrics, registry, std::move(readiness),
                                   std::move(options))) {}

RestGateway::~RestGateway() { Stop(); }

StatusOr<int> RestGateway::Start(const ListenAddress& address) {
  Impl& impl = *impl_;
  if (!impl.options.viewer_dir.empty()) {
    SGALIGN_ASSIGN_OR_RETURN(ViewerFiles viewer, ViewerFiles::Load(impl.options.viewer_dir));
    impl.viewer = std::move(viewer);
  }
  if (!impl.options.tls_cert_file.empty() || !impl.options.tls_key_file.empty()) {
    auto tls = std::make_unique<httplib::SSLServer>(impl.options.tls_cert_file.c_str(),
                                                    impl.options.tls_key_file.c_str());
    if (!tls->is_valid()) {
      return InvalidArgument("cannot load the TLS certificate {} / key {}",
                             impl.options.tls_cert_file, impl.options.tls_key_file);
    }
    impl.server = std::move(tls);
  } else {
    impl.server = std::make_unique<httplib::Server>();
  }
  const int threads = std::max(4, impl.options.threads);
  const int max_queued = std::max(0, impl.options.max_queued_connections);
  impl.server->new_task_queue = [threads, max_queued] {
    return new RestConnectionQueue(static_cast<std::size_t>(threads),
                                   static_cast<std::size_t>(max_queued));
  };
  // httplib creates the listening socket, calls this on it, binds it and listens with its own
  // backlog of 5; the socket is kept here so that its backlog can be widened after the bind.
  auto listening = std::make_shared<std::atomic<int>>(-1);
  impl.server->set_socket_options([listening](socket_t sock) {
    httplib::default_socket_options(sock);
    listening->store(sock);
  });
  impl.server->set_payload_max_length(impl.api.limits().max_message_bytes);
  // A client that sends its request slowly holds a thread for at most this long per read, so
  // `threads` bounds the requests in flight, authenticated or not.
  impl.server->set_read_timeout(std::chrono::seconds(10));
  impl.server->set_keep_alive_max_count(100);
  impl.AddRoutes();
  int port = address.port;
  if (port == 0) {
    port = impl.server->bind_to_any_port(address.host);
    if (port <= 0) return IoError("cannot bind the REST server to {}", address.ToString());
  } else if (!impl.server->bind_to_port(address.host, port)) {
    return IoError("cannot bind the REST server to {}", address.ToString());
  }
  // Listening again on a listening socket only changes its backlog. With httplib's 5, a burst of
  // connections overflows it and the kernel answers the overflow with SYN cookies, some of which
  // fail: those clients see their connection reset before any reply.
  if (::listen(listening->load(), std::max(1, impl.options.listen_backlog)) != 0) {
    return IoError("cannot set the REST listen backlog to {} on {}", impl.options.listen_backlog,
                   address.ToString());
  }
  impl.thread = std::thread([server = impl.server.get()] { server->listen_after_bind(); });
  return port;
}

void RestGateway::Stop() {
  if (!impl_->thread.joinable()) return;
  impl_->server->stop();
  impl_->thread.join();
}

}  // namespace sgalign::service

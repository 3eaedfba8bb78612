#include "service/server/server_flags.h"

#include <filesystem>
#include <thread>

#include "service/rest/viewer_files.h"
#include "sgalign/model/encoder_kernels.h"

namespace sgalign::service {
namespace {

std::string EnvName(const std::string& flag) {
  std::string name = "SGALIGN_";
  for (char c : flag) name.push_back(c == '-' ? '_' : static_cast<char>(std::toupper(c)));
  return name;
}

template <typename T>
void Flag(CLI::App& app, const std::string& name, T* value, const std::string& help) {
  app.add_option("--" + name, *value, help)->envname(EnvName(name))->capture_default_str();
}

}  // namespace

void AddServerFlags(CLI::App& app, ServerFlags* f) {
  Flag(app, "listen", &f->listen, "gRPC listen address host:port");
  Flag(app, "rest-listen", &f->rest_listen, "REST listen address host:port, or 'off'");
  Flag(app, "metrics-listen", &f->metrics_listen,
       "separate /metrics listen address (empty: /metrics on the REST port only)");
  Flag(app, "redis", &f->redis, "Redis URL redis://[:password@]host[:port][/db]; empty = embedded");
  Flag(app, "workers", &f->workers,
       "in-process worker task slots: 0 = none, -1 = one per hardware thread");
  Flag(app, "model", &f->model,
       "model file(s) (safetensors, comma-separated: the first is the default, the others "
       "selectable per request by variant) for the in-process workers, or 'random-init'; empty: "
       "the shipped models/sgalign-inv.safetensors and models/sgaligner.safetensors if found, "
       "else random-init (logged)");
  Flag(app, "vocab", &f->vocab,
       "attribute vocabulary of the model; empty: the one the model names, next to it");
  Flag(app, "token-file", &f->token_file,
       "file of bearer tokens, one a line; with SGALIGN_API_TOKENS, enables authentication");
  Flag(app, "tls-cert", &f->tls_cert, "PEM certificate chain (enables TLS with --tls-key)");
  Flag(app, "tls-key", &f->tls_key, "PEM private key");
  Flag(app, "tls-client-ca", &f->tls_client_ca, "PEM CA: require client certificates (gRPC)");
  Flag(app, "max-queue-depth", &f->max_queue_depth,
       "tasks queued or running before submits get RESOURCE_EXHAUSTED (the bulk lane: mosaics "
       "and their tasks; also the priority lane's unless --max-priority-depth is given)");
  Flag(app, "max-priority-depth", &f->max_priority_depth,
       "align, overlap and register tasks queued or running before such submits get "
       "RESOURCE_EXHAUSTED (the priority lane); default: --max-queue-depth");
  Flag(app, "max-message-mb", &f->max_message_mb, "largest request message / body, MiB");
  Flag(app, "max-mosaic-scenes", &f->max_mosaic_scenes, "most scenes in one mosaic job");
  Flag(app, "max-objects", &f->max_objects, "most objects in one scene");
  Flag(app, "max-points-per-object", &f->max_points_per_object, "most points in one object");
  Flag(app, "max-request-points", &f->max_request_points,
       "most points in all inline scenes of one request");
  Flag(app, "result-ttl-s", &f->result_ttl_s, "seconds a finished job and its result are kept");
  Flag(app, "scene-ttl-s", &f->scene_ttl_s, "seconds an unused scene is kept");
  Flag(app, "visibility-timeout-s", &f->visibility_timeout_s,
       "seconds before a task of a silent worker is delivered again");
  Flag(app, "drain-timeout-s", &f->drain_timeout_s,
       "seconds running tasks may finish at shutdown before they are handed back");
  Flag(app, "max-deliveries", &f->max_deliveries,
       "deliveries of a task before its job fails and the task is dead-lettered");
  Flag(app, "max-align-s", &f->max_align_s,
       "seconds one align task may run before its job fails with DEADLINE_EXCEEDED");
  Flag(app, "max-overlap-s", &f->max_overlap_s,
       "seconds one overlap task may run before its job fails with DEADLINE_EXCEEDED");
  Flag(app, "max-register-s", &f->max_register_s,
       "seconds one register task may run before its job fails with DEADLINE_EXCEEDED");
  Flag(app, "max-mosaic-task-s", &f->max_mosaic_task_s,
       "seconds one task of a mosaic (plan, pair, combine) may run before the job fails");
  Flag(app, "viewer-dir", &f->viewer_dir,
       "folder of the map viewer served at /viewer, or 'off'; empty: viewer/ beside the binary, "
       "else <exe>/../share/sgalign/viewer, else none");
  Flag(app, "port-file", &f->port_file,
       "once serving, write the bound ports here (lines 'grpc N', 'rest N', 'metrics N')");
  Flag(app, "log-level", &f->log_level, "trace, debug, info, warn, error");
  Flag(app, "precision", &f->precision,
       "arithmetic of the models' object encoder: fp32, or bf16 (CPUs with AVX512-BF16, about "
       "2.4x faster; docs/model-speed.md); a CPU without it refuses to start");
}

StatusOr<QueueDepthBudgets> QueueDepthBudgetsFromFlags(const ServerFlags& f) {
  if (f.max_queue_depth <= 0) {
    return InvalidArgument("--max-queue-depth must be positive, got {}", f.max_queue_depth);
  }
  if (f.max_priority_depth && *f.max_priority_depth <= 0) {
    return InvalidArgument(
        "--max-priority-depth must be positive, got {} (leave it out to give the priority lane "
        "the --max-queue-depth budget)",
        *f.max_priority_depth);
  }
  return QueueDepthBudgets{f.max_queue_depth, f.max_priority_depth.value_or(f.max_queue_depth)};
}

StatusOr<AlignmentServerOptions> ServerOptionsFromFlags(const ServerFlags& f,
                                                        std::string_view env_tokens) {
  AlignmentServerOptions o;
  SGALIGN_ASSIGN_OR_RETURN(o.grpc, ParseListenAddress(f.listen));
  if (f.rest_listen.empty() || f.rest_listen == "off") {
    o.rest.reset();
  } else {
    SGALIGN_ASSIGN_OR_RETURN(o.rest, ParseListenAddress(f.rest_listen));
  }
  if (!f.metrics_listen.empty() && f.metrics_listen != "off") {
    SGALIGN_ASSIGN_OR_RETURN(o.metrics, ParseListenAddress(f.metrics_listen));
  }
  if (f.workers < -1) return InvalidArgument("--workers {} must be -1, 0 or more", f.workers);
  o.worker_slots = f.workers == -1
                       ? static_cast<int>(std::max(1U, std::thread::hardware_concurrency()))
                       : f.workers;
  auto positive = [](std::int64_t v, const char* name) -> Status {
    if (v <= 0) return InvalidArgument("--{} must be positive, got {}", name, v);
    return Status::Ok();
  };
  SGALIGN_RETURN_IF_ERROR(QueueDepthBudgetsFromFlags(f).status());
  SGALIGN_RETURN_IF_ERROR(positive(f.max_message_mb, "max-message-mb"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_mosaic_scenes, "max-mosaic-scenes"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_objects, "max-objects"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_points_per_object, "max-points-per-object"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_request_points, "max-request-points"));
  SGALIGN_RETURN_IF_ERROR(positive(f.result_ttl_s, "result-ttl-s"));
  SGALIGN_RETURN_IF_ERROR(positive(f.scene_ttl_s, "scene-ttl-s"));
  SGALIGN_RETURN_IF_ERROR(positive(f.visibility_timeout_s, "visibility-timeout-s"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_deliveries, "max-deliveries"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_align_s, "max-align-s"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_overlap_s, "max-overlap-s"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_register_s, "max-register-s"));
  SGALIGN_RETURN_IF_ERROR(positive(f.max_mosaic_task_s, "max-mosaic-task-s"));
  if (f.max_message_mb > 2047) return InvalidArgument("--max-message-mb is at most 2047");
  if (f.drain_timeout_s < 0) return InvalidArgument("--drain-timeout-s must not be negative");
  if (!model::kernels::PrecisionFromName(f.precision)) {
    return InvalidArgument("--precision '{}': expected fp32 or bf16", f.precision);
  }

  RequestLimits& limits = o.api.limits;
  limits.max_message_bytes = static_cast<std::size_t>(f.max_message_mb) << 20;
  limits.max_mosaic_scenes = f.max_mosaic_scenes;
  limits.scene.max_objects = static_cast<std::size_t>(f.max_objects);
  limits.scene.max_points_per_object = static_cast<std::size_t>(f.max_points_per_object);
  limits.max_request_points = static_cast<std::size_t>(f.max_request_points);

  o.worker.max_deliveries = f.max_deliveries;
  o.worker.drain_timeout = std::chrono::seconds(f.drain_timeout_s);
  o.worker.runtime_limits.align = std::chrono::seconds(f.max_align_s);
  o.worker.runtime_limits.overlap = std::chrono::seconds(f.max_overlap_s);
  o.worker.runtime_limits.registration = std::chrono::seconds(f.max_register_s);
  o.worker.runtime_limits.mosaic = std::chrono::seconds(f.max_mosaic_task_s);
  o.worker.heartbeat_interval =
      std::chrono::milliseconds(std::max<std::int64_t>(1, f.visibility_timeout_s * 1000 / 3));

  SGALIGN_ASSIGN_OR_RETURN(o.auth, TokenAuthenticator::Create(f.token_file, env_tokens));
  o.tls = TlsFiles{f.tls_cert, f.tls_key, f.tls_client_ca};
  if (o.tls.enabled() && (f.tls_cert.empty() || f.tls_key.empty())) {
    return InvalidArgument("--tls-cert and --tls-key go together");
  }
  if (f.viewer_dir == "off") {
    o.viewer_dir.clear();
  } else if (!f.viewer_dir.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(std::filesystem::path(f.viewer_dir) / "index.html", ec)) {
      return NotFound("--viewer-dir {}: no index.html there", f.viewer_dir);
    }
    o.viewer_dir = f.viewer_dir;
  } else {
    o.viewer_dir = FindViewerDir().string();
  }
  return o;
}

}  // namespace sgalign::service

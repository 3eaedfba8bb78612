#include "worker/worker_flags.h"

#include <algorithm>
#include <cctype>
#include <thread>

#include "sgalign/model/encoder_kernels.h"

namespace sgalign::worker {
namespace {

std::string EnvName(const std::string& flag) {
  std::string name = "SGALIGN_";
  for (char c : flag) {
    name.push_back(c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  }
  return name;
}

template <typename T>
void Flag(CLI::App& app, const std::string& name, T* value, const std::string& help) {
  app.add_option("--" + name, *value, help)->envname(EnvName(name))->capture_default_str();
}

Status Positive(std::int64_t value, const char* flag) {
  if (value <= 0) return InvalidArgument("--{} must be positive, got {}", flag, value);
  return Status::Ok();
}

}  // namespace

void AddWorkerFlags(CLI::App& app, WorkerFlags* f) {
  Flag(app, "redis", &f->redis, "Redis URL redis://[:password@]host[:port][/db] (required)");
  Flag(app, "concurrency", &f->concurrency, "tasks run in parallel; 0 = one per hardware thread");
  Flag(app, "metrics-listen", &f->metrics_listen,
       "Prometheus /metrics address host:port, or 'off'");
  Flag(app, "model", &f->model,
       "model file(s) (safetensors, comma-separated: the first is the default), or "
       "'random-init'; empty: the shipped models/sgalign-inv.safetensors and "
       "models/sgaligner.safetensors");
  Flag(app, "vocab", &f->vocab,
       "attribute vocabulary of the model; empty: the one the model names, next to it");
  Flag(app, "worker-id", &f->worker_id,
       "consumer name in the Redis group, unique per process (default <hostname>-<pid>)");
  Flag(app, "threads-per-job", &f->threads_per_job, "threads one embedding call may use");
  Flag(app, "max-deliveries", &f->max_deliveries,
       "deliveries of a task before its job fails and the task is dead-lettered");
  Flag(app, "visibility-timeout-s", &f->visibility_timeout_s,
       "seconds before a task of a silent worker is delivered again");
  Flag(app, "heartbeat-s", &f->heartbeat_s,
       "seconds between visibility renewals of a running task (below half the timeout)");
  Flag(app, "drain-timeout-s", &f->drain_timeout_s,
       "seconds running tasks may finish at shutdown before they are handed back");
  Flag(app, "max-align-s", &f->max_align_s,
       "seconds one align task may run before its job fails with DEADLINE_EXCEEDED");
  Flag(app, "max-overlap-s", &f->max_overlap_s,
       "seconds one overlap task may run before its job fails with DEADLINE_EXCEEDED");
  Flag(app, "max-register-s", &f->max_register_s,
       "seconds one register task may run before its job fails with DEADLINE_EXCEEDED");
  Flag(app, "max-mosaic-task-s", &f->max_mosaic_task_s,
       "seconds one task of a mosaic (plan, pair, combine) may run before the job fails");
  Flag(app, "result-ttl-s", &f->result_ttl_s,
       "seconds a finished job and its result are kept (as the front end's)");
  Flag(app, "scene-ttl-s", &f->scene_ttl_s, "seconds an unused scene is kept (as the front end's)");
  Flag(app, "log-level", &f->log_level, "trace, debug, info, warn, error");
  Flag(app, "precision", &f->precision,
       "arithmetic of the models' object encoder: fp32, or bf16 (CPUs with AVX512-BF16, about "
       "2.4x faster; docs/model-speed.md); a CPU without it refuses to start");
}

Status CheckListenAddress(const std::string& address, const char* flag) {
  const auto colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= address.size()) {
    return InvalidArgument("--{} '{}': expected HOST:PORT", flag, address);
  }
  const std::string port = address.substr(colon + 1);
  if (!std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
      port.size() > 5 || std::stoi(port) > 65535) {
    return InvalidArgument("--{} '{}': port '{}' is not in [0, 65535]", flag, address, port);
  }
  return Status::Ok();
}

StatusOr<WorkerSettings> WorkerSettingsFromFlags(const WorkerFlags& f) {
  WorkerSettings s;
  if (f.redis.empty()) {
    return InvalidArgument(
        "--redis (or SGALIGN_REDIS) is required: sgalign-worker takes its "
        "jobs from a Redis backend shared with the front end");
  }
  SGALIGN_ASSIGN_OR_RETURN(s.backend.redis.endpoint, redis::ParseRedisUrl(f.redis));
  if (f.concurrency < 0)
    return InvalidArgument("--concurrency {} must be 0 or more", f.concurrency);
  const int slots = f.concurrency == 0
                        ? static_cast<int>(std::max(1U, std::thread::hardware_concurrency()))
                        : f.concurrency;
  SGALIGN_RETURN_IF_ERROR(Positive(f.threads_per_job, "threads-per-job"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.max_deliveries, "max-deliveries"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.visibility_timeout_s, "visibility-timeout-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.heartbeat_s, "heartbeat-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.drain_timeout_s, "drain-timeout-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.max_align_s, "max-align-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.max_overlap_s, "max-overlap-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.max_register_s, "max-register-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.max_mosaic_task_s, "max-mosaic-task-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.result_ttl_s, "result-ttl-s"));
  SGALIGN_RETURN_IF_ERROR(Positive(f.scene_ttl_s, "scene-ttl-s"));
  if (2 * f.heartbeat_s > f.visibility_timeout_s) {
    return InvalidArgument(
        "--heartbeat-s {} must be at most half of --visibility-timeout-s {}, "
        "or running tasks are delivered again while they run",
        f.heartbeat_s, f.visibility_timeout_s);
  }
  if (f.metrics_listen.empty() || f.metrics_listen == "off") {
    s.metrics_listen.reset();
  } else {
    SGALIGN_RETURN_IF_ERROR(CheckListenAddress(f.metrics_listen, "metrics-listen"));
    s.metrics_listen = f.metrics_listen;
  }

  // Each task thread holds a connection while it waits for work; the monitor and the metrics
  // sampler need theirs.
  s.backend.redis.max_connections = slots + 4;
  s.backend.queue.visibility_timeout = std::chrono::seconds(f.visibility_timeout_s);
  s.backend.store.result_ttl = std::chrono::seconds(f.result_ttl_s);
  s.backend.store.scene_ttl = std::chrono::seconds(f.scene_ttl_s);

  s.loop.worker_id = f.worker_id;
  s.loop.parallel_tasks = slots;
  s.loop.max_deliveries = f.max_deliveries;
  s.loop.heartbeat_interval = std::chrono::seconds(f.heartbeat_s);
  s.loop.drain_timeout = std::chrono::seconds(f.drain_timeout_s);
  s.loop.runtime_limits.align = std::chrono::seconds(f.max_align_s);
  s.loop.runtime_limits.overlap = std::chrono::seconds(f.max_overlap_s);
  s.loop.runtime_limits.registration = std::chrono::seconds(f.max_register_s);
  s.loop.runtime_limits.mosaic = std::chrono::seconds(f.max_mosaic_task_s);

  s.pipeline.model_path = f.model;
  s.pipeline.vocabulary_path = f.vocab;
  s.pipeline.threads_per_job = f.threads_per_job;
  const auto precision = model::kernels::PrecisionFromName(f.precision);
  if (!precision) return InvalidArgument("--precision '{}': expected fp32 or bf16", f.precision);
  s.pipeline.precision = *precision;
  return s;
}

}  // namespace sgalign::worker

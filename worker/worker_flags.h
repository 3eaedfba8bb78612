// Flags (and their environment variables) of `sgalign-worker`. Every flag --name can also be set
// as SGALIGN_<NAME> (upper case, '-' -> '_'); the command line wins. docs/redis-backend.md
// lists them with the semantics they control.
//
//   --redis redis://[:password@]host[:port][/db]   the shared backend (required; SGALIGN_REDIS)
//   --concurrency N            tasks run in parallel; 0 = one per hardware thread      [0]
//   --metrics-listen HOST:PORT /metrics, /healthz, /readyz; 'off' = none    [127.0.0.1:9464]
//   --model FILE[,FILE]|random-init  the model(s), the first the default
//                              [models/sgalign-inv.safetensors,models/sgaligner.safetensors]
//   --vocab FILE               its attribute vocabulary        [the one the model names]
//   --worker-id ID             consumer name in the Redis group       [<hostname>-<pid>]
//   --threads-per-job N        threads one embedding call may use                      [1]
//   --max-deliveries N         deliveries of a task before its job fails, dead-lettered [5]
//   --visibility-timeout-s S   a silent worker's task is delivered again after this    [60]
//   --heartbeat-s S            a running task's visibility is renewed this often       [10]
//   --drain-timeout-s S        on SIGTERM, running tasks may finish this long          [30]
//   --max-align-s S --max-overlap-s S --max-register-s S --max-mosaic-task-s S
//                              the longest one task of the kind may run; then its job FAILS
//                              with DEADLINE_EXCEEDED and the slot is freed   [300 300 600 600]
//   --result-ttl-s S --scene-ttl-s S   lifetimes, the same as the front end's     [86400]
//   --log-level LEVEL          trace, debug, info, warn, error                       [info]
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "service/redis/redis_backend.h"
#include "service/worker/worker_loop.h"
#include "sgalign/core/status.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign::worker {

struct WorkerFlags {
  std::string redis;
  int concurrency = 0;
  std::string metrics_listen = "127.0.0.1:9464";
  std::string model;
  std::string vocab;
  std::string worker_id;
  int threads_per_job = 1;
  int max_deliveries = 5;
  std::int64_t visibility_timeout_s = 60;
  std::int64_t heartbeat_s = 10;
  std::int64_t drain_timeout_s = 30;
  std::int64_t max_align_s = 300;
  std::int64_t max_overlap_s = 300;
  std::int64_t max_register_s = 600;
  std::int64_t max_mosaic_task_s = 600;
  std::int64_t result_ttl_s = 24 * 3600;
  std::int64_t scene_ttl_s = 24 * 3600;
  std::string log_level = "info";
  std::string precision = "fp32";  // the object encoder's arithmetic (model::kernels::Precision)
};

void AddWorkerFlags(CLI::App& app, WorkerFlags* flags);

// What the flags configure, checked. INVALID_ARGUMENT names the flag at fault.
struct WorkerSettings {
  redis::RedisBackendOptions backend;
  service::WorkerOptions loop;
  PipelineConfig pipeline;
  std::optional<std::string> metrics_listen;  // nullopt = no metrics endpoint
};

StatusOr<WorkerSettings> WorkerSettingsFromFlags(const WorkerFlags& flags);

// "host:port" with a non-empty host and a port in [0, 65535] (0: any free port).
Status CheckListenAddress(const std::string& address, const char* flag);

}  // namespace sgalign::worker

// Flags (and their environment variables) of `sgalign-server`. Every flag --name can also be
// set as SGALIGN_<NAME> (upper case, '-' -> '_'); a flag given on the command line wins.
//
//   --listen HOST:PORT            gRPC address                     [127.0.0.1:50051]
//   --rest-listen HOST:PORT|off   REST/JSON facade (+ /metrics)    [127.0.0.1:8080]
//   --metrics-listen HOST:PORT    a separate /metrics server       [off]
//   --redis redis://...           Redis backend; empty = embedded  [embedded]
//   --workers N                   in-process worker task slots; 0 = none (front end only);
//                                 -1 = one per hardware thread     [-1]
//   --model FILE[,FILE]|random-init  the model(s) (safetensors; the first is the default, the
//                                 others selectable per request); default: the shipped
//                                 models/sgalign-inv.safetensors + models/sgaligner.safetensors,
//                                 else a random-init model with a warning (served_model.h)
//   --vocab FILE                  its attribute vocabulary [named by the model, next to it]
//   --token-file FILE             bearer tokens, one a line (also SGALIGN_API_TOKENS=a,b)
//   --tls-cert FILE --tls-key FILE [--tls-client-ca FILE]           TLS for gRPC and REST
//   limits: --max-queue-depth --max-message-mb --max-mosaic-scenes --max-objects
//           --max-points-per-object --max-request-points
//   --max-priority-depth N        depth budget of the queue's priority lane (align, overlap,
//                                 register); --max-queue-depth is the bulk lane's (mosaics)
//                                 [--max-queue-depth]
//   lifetimes: --result-ttl-s --scene-ttl-s --visibility-timeout-s --drain-timeout-s
//   retries: --max-deliveries
//   task runtime (the longest one task may run, whatever the job's timeout; past it the job
//   FAILS with DEADLINE_EXCEEDED and its slot is freed): --max-align-s [300] --max-overlap-s
//           [300] --max-register-s [600] --max-mosaic-task-s [600] (each plan/pair/combine)
//   --viewer-dir DIR|off          the map viewer's files, served at /viewer; default: viewer/
//                                 beside the binary, else <exe>/../share/sgalign/viewer
//                                 (service/rest/viewer_files.h); off: no viewer
//   --port-file FILE              once serving, write the bound ports (lines "grpc N", "rest N",
//                                 "metrics N"): for scripts that listen on port 0
//   --log-level LEVEL             trace, debug, info, warn, error   [info]
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "service/server/alignment_server.h"

namespace sgalign::service {

struct ServerFlags {
  std::string listen = "127.0.0.1:50051";
  std::string rest_listen = "127.0.0.1:8080";
  std::string metrics_listen;
  std::string redis;
  int workers = -1;
  std::string model;
  std::string vocab;
  std::string token_file;
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  std::int64_t max_queue_depth = 10'000;
  std::optional<std::int64_t> max_priority_depth;  // unset: max_queue_depth
  int max_message_mb = 64;
  int max_mosaic_scenes = 500;
  std::int64_t max_objects = 10'000;
  std::int64_t max_points_per_object = 2'000'000;
  std::int64_t max_request_points = 100'000'000;
  std::int64_t result_ttl_s = 24 * 3600;
  std::int64_t scene_ttl_s = 24 * 3600;
  std::int64_t visibility_timeout_s = 60;
  std::int64_t drain_timeout_s = 30;
  int max_deliveries = 5;
  std::int64_t max_align_s = 300;
  std::int64_t max_overlap_s = 300;
  std::int64_t max_register_s = 600;
  std::int64_t max_mosaic_task_s = 600;
  std::string viewer_dir;
  std::string port_file;
  std::string log_level = "info";
  std::string precision = "fp32";  // the object encoder's arithmetic (model::kernels::Precision)
};

void AddServerFlags(CLI::App& app, ServerFlags* flags);

// The server options the flags describe; `env_tokens` is the value of SGALIGN_API_TOKENS.
// INVALID_ARGUMENT for a malformed address or value out of range; the token file's errors.
StatusOr<AlignmentServerOptions> ServerOptionsFromFlags(const ServerFlags& flags,
                                                        std::string_view env_tokens);

// The depth budget of each lane of the job queue (service/queue/job_queue.h, lanes), for the
// backend's EmbeddedQueueOptions or RedisQueueOptions: the bulk lane (mosaics and their tasks)
// gets --max-queue-depth, the priority lane (align, overlap, register, the synchronous calls)
// --max-priority-depth, or --max-queue-depth when that is not given. INVALID_ARGUMENT, naming
// the flag, for a budget that is not positive.
struct QueueDepthBudgets {
  std::int64_t bulk = 0;
  std::int64_t priority = 0;
};
StatusOr<QueueDepthBudgets> QueueDepthBudgetsFromFlags(const ServerFlags& flags);

}  // namespace sgalign::service

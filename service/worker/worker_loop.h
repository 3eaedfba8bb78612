// WorkerLoop: takes tasks from a JobQueue, runs the AlignmentPipeline, stores results, acks.
// Backend-agnostic: `sgalign-server` runs it over the embedded backend, `sgalign-worker` over
// Redis; both only construct a ServiceBackend and this loop.
//
// Per task (payload: sgalign.internal.Task, proto/sgalign/internal/task.proto):
//   1. Dequeue. If delivery_count > max_deliveries: the job FAILS (ABORTED, "gave up after N
//      deliveries: <last error>") and the message is dead-lettered. Unparseable payloads are
//      dead-lettered at once.
//   2. Skip (ack) if the job is terminal (cancelled, or finished by an earlier delivery).
//   3. MarkRunning; load the scenes by ref from the SceneStore (decoded scenes cached by ref:
//      the content address makes the cache exact); run the pipeline; Finish(); then Ack.
//      Ack strictly after the result is stored: a crash in between redelivers the message and
//      the second Finish() is a no-op (idempotent result write).
//   4. Errors: backend errors (UNAVAILABLE, ...) release the message with exponential backoff
//      (bounded retries); errors of the request itself (INVALID_ARGUMENT, ...) fail the job.
// Mosaic jobs of N scenes: the "plan" task enqueues N-1 pair tasks (every scene registered to the
// origin scene, as in the paper); each pair task stores its edge with PutPartResult() and
// reports progress (pairs done / total); the task that stores the last pair enqueues the combine
// task, which calls AlignmentPipeline::CombineMosaic and finishes the job. Any worker may take
// any of these tasks.
// Cancellation and deadlines: a monitor thread polls the records of running tasks every
// `monitor_interval`; a cancelled job or a passed deadline sets the JobControl's cancel flag and
// the task's outcome is CANCELLED / DEADLINE_EXCEEDED. The same thread Touch()es in-flight
// messages so a long task keeps its visibility.
// Shutdown: Stop() stops taking tasks, lets running ones finish for `drain_timeout`, then
// cancels the rest and hands them back (Release + MarkQueued) for another worker.
//
// Thread-safety: Start() and Stop() from one controlling thread. Ownership: the backend, the
// pipeline and the metrics (may be null) are borrowed and must outlive the loop.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "service/backend.h"
#include "service/metrics/service_metrics.h"
#include "sgalign/core/status.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign::service {

struct WorkerOptions {
  std::string worker_id;                 // unique per process; empty = "<hostname>-<pid>"
  int parallel_tasks = 0;                // tasks run at once; 0 = hardware threads
  int max_deliveries = 5;                // bounded retries: then FAILED + dead letter
  std::chrono::milliseconds dequeue_wait{500};
  std::chrono::milliseconds monitor_interval{200};
  std::chrono::milliseconds retry_backoff{200};      // doubled per delivery, capped at 30 s
  std::chrono::milliseconds drain_timeout{30'000};
  std::size_t scene_cache_entries = 512;  // decoded scenes kept, least recently used dropped
};

class WorkerLoop {
 public:
  WorkerLoop(ServiceBackend& backend, const AlignmentPipeline& pipeline, ServiceMetrics* metrics,
             WorkerOptions options);
  ~WorkerLoop();  // Stop()s if running
  WorkerLoop(const WorkerLoop&) = delete;
  WorkerLoop& operator=(const WorkerLoop&) = delete;

  // Starts the task threads and the monitor. FAILED_PRECONDITION if already started.
  Status Start();
  // Graceful shutdown as above; blocks until every thread ended. Idempotent.
  void Stop();

  const std::string& worker_id() const;
  // Tasks finished (acked) since Start(), for tests and logs.
  std::int64_t tasks_done() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgalign::service

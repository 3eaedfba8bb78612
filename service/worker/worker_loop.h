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
// Localize jobs: one task. A scene map is loaded like any scene; a mosaic map is built from the
// mosaic job's stored request (scene refs) and result (poses, kept edges) and its placed scenes
// (BuildMosaicMap, sgalign/pipeline/mosaic_map.h), then Localize (localization.h) runs.
// Mosaic jobs of N scenes: the "plan" task enqueues N-1 pair tasks (every scene registered to the
// origin scene, as in the paper); each pair task stores its edge with PutPartResult() and
// reports progress (pairs done / total); the task that stores the last pair enqueues the combine
// task, which calls AlignmentPipeline::CombineMosaic and finishes the job. Any worker may take
// any of these tasks.
// Cancellation and deadlines: every task first checks its job (a cancelled job's tasks are
// acked and skipped, a job past its deadline FAILS with DEADLINE_EXCEEDED); a monitor thread
// polls the records of running tasks every `monitor_interval`. A cancelled job's pipeline call
// has its result discarded. A task past its job's deadline, or running longer than the server's
// limit for its kind (`runtime_limits`, enforced for jobs submitted without a timeout too), is
// ended by the monitor at once: its job FAILS with DEADLINE_EXCEEDED, the message is acked, and
// its slot is freed by starting a replacement task thread (AlignmentPipeline calls cannot be
// interrupted: the overrunning call goes on in its own thread, its result is discarded, and that
// thread exits when it returns). At most `parallel_tasks` such overrunning threads get a
// replacement; past that, a slot stays taken until its call returns. Mosaics stop at the next
// pair. The same thread Touch()es in-flight messages every `heartbeat_interval` so a long task
// keeps its visibility.
// Exceptions: one thrown by the pipeline (or anything a task calls) FAILS that job with INTERNAL
// and the exception's message; the worker goes on.
// Shutdown: Stop() stops taking tasks and lets running ones finish for `drain_timeout`; tasks
// still running then are handed back at once (Release + MarkQueued) so another worker can take
// them, and Stop() returns when their pipeline calls have ended (their late results are written
// idempotently, never acked).
//
// Thread-safety: Start() and Stop() from one controlling thread. Ownership: the backend, the
// pipeline and the metrics (may be null) are borrowed and must outlive the loop.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "service/backend.h"
#include "service/job_record.h"
#include "service/metrics/service_metrics.h"
#include "sgalign/core/status.h"
#include "sgalign/pipeline/pipeline.h"

namespace sgalign::service {

// The longest one task may run, by kind, whatever the job's own timeout (the server's bound).
struct TaskRuntimeLimits {
  std::chrono::milliseconds align{300'000};
  std::chrono::milliseconds overlap{300'000};
  std::chrono::milliseconds registration{600'000};  // register, localize and changes jobs
  std::chrono::milliseconds mosaic{600'000};  // each task of a mosaic: plan, pair, combine

  std::chrono::milliseconds For(JobKind kind) const;
};

struct WorkerOptions {
  std::string worker_id;   // unique per process; empty = "<hostname>-<pid>"
  int parallel_tasks = 0;  // tasks run at once; 0 = hardware threads
  int max_deliveries = 5;  // bounded retries: then FAILED + dead letter
  std::chrono::milliseconds dequeue_wait{500};
  std::chrono::milliseconds monitor_interval{200};
  std::chrono::milliseconds retry_backoff{200};          // doubled per delivery, capped at 30 s
  std::chrono::milliseconds heartbeat_interval{10'000};  // Touch(); keep < visibility timeout / 2
  std::chrono::milliseconds drain_timeout{30'000};
  std::size_t scene_cache_entries = 512;        // decoded scenes kept, least recently used dropped
  std::size_t scene_cache_points = 50'000'000;  // and at most about this many points in all
  TaskRuntimeLimits runtime_limits;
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
  // Tasks the monitor ended because they overran (their calls may still be running).
  std::int64_t tasks_overrun() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgalign::service

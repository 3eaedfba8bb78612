// The body of `sgalign-worker`: a WorkerLoop over the Redis backend, with Prometheus metrics,
// until SIGTERM or SIGINT. Separate from main() so that a test build can run the very same
// process around a scripted AlignmentPipeline (tests/service/redis/).
//
// Shutdown: on the first SIGTERM/SIGINT the worker stops taking tasks, lets running ones finish
// for the drain timeout, hands the rest back to the queue (another worker takes them at once),
// and exits 0. A worker killed outright (SIGKILL, OOM, lost machine) leaves its tasks pending
// in the consumer group; another worker reclaims them after the visibility timeout.
#pragma once

#include <functional>
#include <memory>

#include "sgalign/pipeline/pipeline.h"
#include "worker/worker_flags.h"

namespace sgalign::worker {

using PipelineFactory =
    std::function<StatusOr<std::unique_ptr<AlignmentPipeline>>(const PipelineConfig&)>;

// Blocks SIGTERM and SIGINT in the calling thread (do it before any other thread starts: they
// inherit the mask), runs the worker, and returns the process exit code: 0 after a graceful
// shutdown, 1 when it could not start (the reason is logged).
int RunWorkerProcess(const WorkerSettings& settings, const PipelineFactory& make_pipeline);

}  // namespace sgalign::worker

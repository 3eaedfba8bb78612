// The embedded backend of JobQueue: an in-process queue for one process (a laptop, a test, the
// default `sgalign-server`). Nothing survives the process; the JobQueue contract (job_queue.h)
// holds otherwise in full, visibility timeout and dead letters included.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

#include "service/queue/job_queue.h"

namespace sgalign::service {

struct EmbeddedQueueOptions {
  std::int64_t max_depth = 10'000;  // the bulk lane's depth budget
  // The priority lane's depth budget (job_queue.h, lanes); unset: max_depth.
  std::optional<std::int64_t> max_priority_depth;
  std::chrono::milliseconds visibility_timeout{60'000};
  std::int64_t max_dead_letters = 10'000;  // oldest dropped beyond this
  // Time source for visibility and delays; tests may inject one. Default: steady_clock::now.
  std::function<std::chrono::steady_clock::time_point()> now;
};

std::unique_ptr<JobQueue> NewEmbeddedJobQueue(const EmbeddedQueueOptions& options = {});

}  // namespace sgalign::service

// ServiceBackend: the queue and the stores one deployment shares. The front end and the worker
// loop take a ServiceBackend& and never know which backend is behind it.
//   embedded: NewEmbeddedBackend() (this file), one process.
//   Redis:    service/redis/ (same three interfaces over one Redis server).
//
// Ownership: the backend owns its parts; it must outlive every front end and worker loop using
// it. Thread-safety: that of the parts (all thread-safe).
#pragma once

#include <memory>

#include "service/queue/embedded_job_queue.h"
#include "service/queue/job_admission.h"
#include "service/queue/job_queue.h"
#include "service/store/embedded_stores.h"
#include "service/store/job_store.h"
#include "service/store/scene_store.h"

namespace sgalign::service {

struct ServiceBackend {
  std::unique_ptr<JobQueue> queue;
  std::unique_ptr<JobStore> jobs;
  std::unique_ptr<SceneStore> scenes;
  // Record + first task in one step (job_admission.h). Null: the front end makes a locked
  // admission over `jobs` and `queue` itself (atomic within its process only).
  std::unique_ptr<JobAdmission> admission;
};

ServiceBackend NewEmbeddedBackend(const EmbeddedQueueOptions& queue_options = {},
                                  const EmbeddedStoreOptions& store_options = {});

}  // namespace sgalign::service

#include "service/backend.h"

namespace sgalign::service {

ServiceBackend NewEmbeddedBackend(const EmbeddedQueueOptions& queue_options,
                                  const EmbeddedStoreOptions& store_options) {
  ServiceBackend backend;
  backend.queue = NewEmbeddedJobQueue(queue_options);
  backend.jobs = NewEmbeddedJobStore(store_options);
  backend.scenes = NewEmbeddedSceneStore(store_options);
  backend.admission = NewLockedJobAdmission(*backend.jobs, *backend.queue);
  return backend;
}

}  // namespace sgalign::service

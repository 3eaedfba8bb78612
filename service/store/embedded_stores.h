// The embedded backends of JobStore and SceneStore: in-process maps guarded by a mutex, with the
// full contract of job_store.h and scene_store.h (TTLs, idempotency, waiting). Nothing survives
// the process.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

#include "service/job_record.h"
#include "service/store/job_store.h"
#include "service/store/scene_store.h"

namespace sgalign::service {

struct EmbeddedStoreOptions {
  std::chrono::seconds result_ttl{24 * 3600};
  std::chrono::seconds scene_ttl{24 * 3600};
  std::int64_t max_scene_bytes = std::int64_t{8} << 30;  // RESOURCE_EXHAUSTED beyond
  // Time source for TTLs; tests may inject one. Default: system_clock::now.
  std::function<WallTime()> now;
};

std::unique_ptr<JobStore> NewEmbeddedJobStore(const EmbeddedStoreOptions& options = {});
std::unique_ptr<SceneStore> NewEmbeddedSceneStore(const EmbeddedStoreOptions& options = {});

}  // namespace sgalign::service

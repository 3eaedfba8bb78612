// Scenes referenced by unfinished jobs stay stored. A scene expires `scene_ttl` after its last
// upload or use (scene_store.h); a job that waits in the queue longer than that, or a mosaic
// whose later pairs read a scene after it, would fail with NOT_FOUND although the client
// uploaded the scene and submitted in time. KeepScenesOfUnfinishedJobsAlive() restarts the TTL
// of every scene a QUEUED or RUNNING job references; the front end's sweeper runs it
// (AlignmentApi::KeepScenesOfUnfinishedJobsAlive, ApiOptions::orphan_sweep_interval), which
// keeps such scenes as long as the interval is below `scene_ttl`.
//
// Works on any JobStore and SceneStore; the caller names a job's scenes (the store keys of
// them, tenant scope included), since records keep their request as opaque bytes.
// Thread-safety: as the stores'; concurrent passes are harmless (each only restarts TTLs).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "service/store/job_store.h"
#include "service/store/scene_store.h"

namespace sgalign::service {

// The scene store keys a job reads (SceneStoreKey(tenant, ref) for each of its scene refs).
using SceneKeysOfJob = std::function<std::vector<std::string>(const JobRecord& record)>;

struct SceneKeepAlive {
  std::int64_t jobs = 0;     // unfinished jobs looked at
  std::int64_t scenes = 0;   // distinct scenes whose TTL was restarted
  std::int64_t missing = 0;  // referenced scenes no longer stored (those jobs will fail)
};

// One pass over the QUEUED and RUNNING jobs. A job that ends or is erased during the pass is
// skipped; a store failure ends the pass with that status.
StatusOr<SceneKeepAlive> KeepScenesOfUnfinishedJobsAlive(JobStore& jobs, SceneStore& scenes,
                                                         const SceneKeysOfJob& scene_keys_of);

}  // namespace sgalign::service

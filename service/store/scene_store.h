// SceneStore: uploaded scene graphs, content-addressed. The key is the scene ref
// "sha256:<64 hex digits>" of the canonical serialisation (service/api/scene_codec.h), computed
// by the caller; the value is the opaque serialized scene (a sgalign.v1.SceneGraph). Because the
// key is the content, storing the same scene twice stores it once, and everything derived from
// it (embeddings) can be cached by ref.
//
// Contract every backend implements:
// - Put() of an existing ref keeps the stored bytes and refreshes its TTL (created = false).
// - Entries expire `scene_ttl` after their last Put(), Get() or Touch() (use keeps a scene
//   alive); Get() of an unknown or expired ref is NOT_FOUND.
// - Backend failures are UNAVAILABLE.
//
// Thread-safety: every method may be called concurrently from any thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "sgalign/core/status.h"

namespace sgalign::service {

struct SceneStoreStats {
  std::int64_t scenes = 0;
  std::int64_t bytes = 0;  // sum of the stored values' sizes
};

class SceneStore {
 public:
  virtual ~SceneStore() = default;
  SceneStore() = default;
  SceneStore(const SceneStore&) = delete;
  SceneStore& operator=(const SceneStore&) = delete;

  // Returns true if the scene was new.
  virtual StatusOr<bool> Put(const std::string& scene_ref, std::string bytes) = 0;
  virtual StatusOr<std::string> Get(const std::string& scene_ref) = 0;
  virtual StatusOr<bool> Contains(const std::string& scene_ref) = 0;
  // Restarts the TTL of a stored scene without reading it (a queued job still needs it).
  // Returns false when the ref is not stored (never uploaded, or expired).
  virtual StatusOr<bool> Touch(const std::string& scene_ref) = 0;
  virtual StatusOr<SceneStoreStats> Stats() = 0;
};

}  // namespace sgalign::service

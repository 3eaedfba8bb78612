// SceneCache: decoded scene graphs of one worker process, by scene ref, least recently used
// dropped first. A scene ref is the SHA-256 of the scene's content, so an entry can never be
// stale: the cache needs no invalidation. Every task of a mosaic shares the origin scene, and
// repeated alignments against one map share it too.
//
// Thread-safety: all methods are thread-safe. Entries are shared, immutable scenes.
#pragma once

#include <cstddef>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"

namespace sgalign::service {

class SceneCache {
 public:
  // Holds at most `max_entries` scenes and about `max_points` points in all (at least one
  // scene, however large).
  SceneCache(std::size_t max_entries, std::size_t max_points);

  using Loader = std::function<StatusOr<SceneGraph>(const std::string& ref)>;

  // The cached scene, or loads it (outside the lock) and caches it. *hit says which.
  StatusOr<std::shared_ptr<const SceneGraph>> GetOrLoad(const std::string& ref,
                                                         const Loader& load, bool* hit);
  std::size_t size() const;

 private:
  struct Entry {
    std::shared_ptr<const SceneGraph> scene;
    std::size_t points = 0;
    std::list<std::string>::iterator lru;
  };
  void EvictLocked();

  const std::size_t max_entries_;
  const std::size_t max_points_;
  mutable std::mutex mu_;
  std::unordered_map<std::string, Entry> entries_;  // guarded by mu_
  std::list<std::string> lru_;                      // most recent first; guarded by mu_
  std::size_t points_ = 0;                          // guarded by mu_
};

}  // namespace sgalign::service

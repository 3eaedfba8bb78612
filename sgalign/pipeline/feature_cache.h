// FeatureCache: pre-processed SceneFeatures by scene content, least recently used dropped.
//
// The key is a 64-bit fingerprint of everything pre-processing reads (SceneFingerprint), so a
// hit is exact up to hash collisions (2^-64 per pair of scenes). Thread-safe: one mutex guards
// the map; values are shared immutable objects, so a caller keeps using an entry after it is
// evicted.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>

#include "sgalign/core/scene_graph.h"
#include "sgalign/pipeline/pipeline.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

// FNV-1a 64 over the scene id, objects (id, label, attributes, points) and relationships.
std::uint64_t SceneFingerprint(const SceneGraph& graph);

class FeatureCache {
 public:
  explicit FeatureCache(std::size_t max_entries) : max_entries_(max_entries) {}

  // The cached features, or nullptr (counted as a miss).
  std::shared_ptr<const SceneFeatures> Find(std::uint64_t key);
  void Insert(std::uint64_t key, std::shared_ptr<const SceneFeatures> features);
  PipelineCacheStats stats() const;

 private:
  using Lru = std::list<std::uint64_t>;
  struct Entry {
    std::shared_ptr<const SceneFeatures> features;
    Lru::iterator position;
  };

  const std::size_t max_entries_;
  mutable std::mutex mutex_;
  Lru lru_;                                         // guarded by mutex_, most recent first
  std::unordered_map<std::uint64_t, Entry> map_;    // guarded by mutex_
  std::uint64_t hits_ = 0;                          // guarded by mutex_
  std::uint64_t misses_ = 0;                        // guarded by mutex_
};

}  // namespace sgalign

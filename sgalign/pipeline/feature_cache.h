// FeatureCache: pre-processed SceneFeatures by scene content, least recently used dropped
// (ContentCache: the same for any per-scene value).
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

// A 64-bit content hash over the scene id, objects (id, label, attributes, points, placement)
// and relationships (never 0).
std::uint64_t ComputeSceneFingerprint(const SceneGraph& graph);
// The key caches use: graph.content_key when set, else ComputeSceneFingerprint(graph).
std::uint64_t SceneFingerprint(const SceneGraph& graph);

// The key of a scene's embeddings: its fingerprint, the origin its points were seen about
// (method.md section 2; zero for the invariant frame) and the modalities embedded.
std::uint64_t EmbeddingKey(std::uint64_t scene_key, const Eigen::Vector3f& origin,
                           std::uint8_t modality_bits);

// One value per scene content, least recently used dropped: FeatureCache for pre-processed
// features, and the pipeline's per-scene screening embeddings (global mosaics).
template <typename Value>
class ContentCache {
 public:
  explicit ContentCache(std::size_t max_entries) : max_entries_(max_entries) {}

  // The cached value, or nullptr (counted as a miss).
  std::shared_ptr<const Value> Find(std::uint64_t key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = map_.find(key);
    if (it == map_.end()) {
      ++misses_;
      return nullptr;
    }
    ++hits_;
    lru_.splice(lru_.begin(), lru_, it->second.position);
    return it->second.value;
  }

  void Insert(std::uint64_t key, std::shared_ptr<const Value> value) {
    if (max_entries_ == 0) return;
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = map_.find(key);
    if (it != map_.end()) {
      it->second.value = std::move(value);
      lru_.splice(lru_.begin(), lru_, it->second.position);
      return;
    }
    lru_.push_front(key);
    map_.emplace(key, Entry{std::move(value), lru_.begin()});
    while (map_.size() > max_entries_) {
      map_.erase(lru_.back());
      lru_.pop_back();
    }
  }

  PipelineCacheStats stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return {hits_, misses_, map_.size()};
  }

 private:
  using Lru = std::list<std::uint64_t>;
  struct Entry {
    std::shared_ptr<const Value> value;
    Lru::iterator position;
  };

  const std::size_t max_entries_;
  mutable std::mutex mutex_;
  Lru lru_;                                       // guarded by mutex_, most recent first
  std::unordered_map<std::uint64_t, Entry> map_;  // guarded by mutex_
  std::uint64_t hits_ = 0;                        // guarded by mutex_
  std::uint64_t misses_ = 0;                      // guarded by mutex_
};

using FeatureCache = ContentCache<SceneFeatures>;

}  // namespace sgalign

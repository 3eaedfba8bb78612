#include "service/worker/scene_cache.h"

namespace sgalign::service {
namespace {

std::size_t PointsOf(const SceneGraph& scene) {
  std::size_t n = scene.TotalObjectPoints();
  if (scene.scan_cloud) n += scene.scan_cloud->points.size();
  return n;
}

}  // namespace

SceneCache::SceneCache(std::size_t max_entries, std::size_t max_points)
    : max_entries_(max_entries == 0 ? 1 : max_entries), max_points_(max_points) {}

StatusOr<std::shared_ptr<const SceneGraph>> SceneCache::GetOrLoad(const std::string& ref,
                                                                   const Loader& load, bool* hit) {
  {
    std::lock_guard lock(mu_);
    auto it = entries_.find(ref);
    if (it != entries_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.lru);
      *hit = true;
      return it->second.scene;
    }
  }
  *hit = false;
  SGALIGN_ASSIGN_OR_RETURN(SceneGraph scene, load(ref));
  auto shared = std::make_shared<const SceneGraph>(std::move(scene));
  std::lock_guard lock(mu_);
  auto it = entries_.find(ref);
  if (it != entries_.end()) return it->second.scene;  // another thread loaded it meanwhile
  lru_.push_front(ref);
  const std::size_t points = PointsOf(*shared);
  entries_.emplace(ref, Entry{shared, points, lru_.begin()});
  points_ += points;
  EvictLocked();
  return std::shared_ptr<const SceneGraph>(shared);
}

std::size_t SceneCache::size() const {
  std::lock_guard lock(mu_);
  return entries_.size();
}

void SceneCache::EvictLocked() {
  while (entries_.size() > 1 && (entries_.size() > max_entries_ || points_ > max_points_)) {
    const std::string& victim = lru_.back();
    auto it = entries_.find(victim);
    points_ -= it->second.points;
    entries_.erase(it);
    lru_.pop_back();
  }
}

}  // namespace sgalign::service

// Nearest neighbours among 3-D points: a kd-tree (nanoflann) behind a small value-type interface,
// shared by the reconstruction metrics, the modified Chamfer distance, ICP, normal estimation,
// the benchmark generator (captures) and its realism statistics.
//
// Ownership: the tree keeps its own copy of the points. Thread-safety: after construction every
// query is const and may run from any number of threads at once.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace sgalign {

struct Neighbour {
  std::uint32_t index = 0;       // into points()
  float squared_distance = 0.F;  // metres squared
};

class PointKdTree {
 public:
  explicit PointKdTree(std::vector<Eigen::Vector3f> points);
  ~PointKdTree();
  PointKdTree(PointKdTree&&) noexcept;
  PointKdTree& operator=(PointKdTree&&) noexcept;
  PointKdTree(const PointKdTree&) = delete;
  PointKdTree& operator=(const PointKdTree&) = delete;

  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const std::vector<Eigen::Vector3f>& points() const { return points_; }

  // The closest point, or nullopt when the tree is empty.
  std::optional<Neighbour> Nearest(const Eigen::Vector3f& query) const;
  // The closest point if it lies within `max_squared_distance` (inclusive), else nullopt: the
  // same answer as Nearest() filtered by that bound, found faster because the search prunes
  // every branch beyond it (ICP's correspondences, truncated scores).
  std::optional<Neighbour> NearestWithin(const Eigen::Vector3f& query,
                                         float max_squared_distance) const;
  // Up to this many points, on CPUs with AVX-512, Nearest and NearestWithin scan every point
  // 16 at a time instead of descending the tree (several times faster at the few hundred
  // points of an object's samples; point_scan.h): the same point and distance, to the bit,
  // except that among points at exactly the same distance the scan takes the lowest index.
  static constexpr std::size_t kScanMaxPoints = 512;
  // Up to k closest points, closest first (fewer when the tree holds fewer). Clears `out`.
  void KNearest(const Eigen::Vector3f& query, std::size_t k, std::vector<Neighbour>& out) const;
  // Every point closer than `radius`, closest first. Clears `out`.
  void WithinRadius(const Eigen::Vector3f& query, float radius, std::vector<Neighbour>& out) const;

 private:
  struct Index;
  std::vector<Eigen::Vector3f> points_;
  std::unique_ptr<Index> index_;
};

}  // namespace sgalign

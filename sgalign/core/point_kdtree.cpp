#include "sgalign/core/point_kdtree.h"

#include <cmath>
#include <limits>
#include <utility>

#include <nanoflann.hpp>

#include "sgalign/core/point_scan.h"

namespace sgalign {
namespace {

// nanoflann's dataset concept over a vector of Eigen points.
struct PointSource {
  const std::vector<Eigen::Vector3f>* points = nullptr;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*points)[i][static_cast<Eigen::Index>(dim)];
  }
  template <class Box>
  bool kdtree_get_bbox(Box& /*unused*/) const {
    return false;
  }
};

detail::PointColumns ToColumns(const std::vector<Eigen::Vector3f>& points) {
  detail::PointColumns c;
  c.size = points.size();
  const std::size_t lanes = detail::kScanLanes;
  const std::size_t padded = (points.size() + lanes - 1) / lanes * lanes;
  c.x.assign(padded, detail::kScanFar);
  c.y.assign(padded, detail::kScanFar);
  c.z.assign(padded, detail::kScanFar);
  for (std::size_t i = 0; i < points.size(); ++i) {
    c.x[i] = points[i].x();
    c.y[i] = points[i].y();
    c.z[i] = points[i].z();
  }
  return c;
}

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointSource>,
                                                 PointSource, 3, std::uint32_t>;

}  // namespace

struct PointKdTree::Index {
  explicit Index(const std::vector<Eigen::Vector3f>* points)
      : source{points},
        tree(3, source, nanoflann::KDTreeSingleIndexAdaptorParams(16)),
        scan(!points->empty() && points->size() <= kScanMaxPoints && detail::CanScan()) {
    if (scan) columns = ToColumns(*points);
  }
  PointSource source;
  Tree tree;
  bool scan;  // Nearest and NearestWithin scan `columns` (point_scan.h)
  detail::PointColumns columns;
};

PointKdTree::PointKdTree(std::vector<Eigen::Vector3f> points)
    : points_(std::move(points)), index_(std::make_unique<Index>(&points_)) {}

PointKdTree::~PointKdTree() = default;
// Moving a std::vector keeps its buffer, so the index's pointer to points_ must follow the new
// owner: rebuild the adaptor's pointer after the move.
PointKdTree::PointKdTree(PointKdTree&& other) noexcept
    : points_(std::move(other.points_)), index_(std::move(other.index_)) {
  if (index_) index_->source.points = &points_;
}
PointKdTree& PointKdTree::operator=(PointKdTree&& other) noexcept {
  points_ = std::move(other.points_);
  index_ = std::move(other.index_);
  if (index_) index_->source.points = &points_;
  return *this;
}

std::optional<Neighbour> PointKdTree::Nearest(const Eigen::Vector3f& query) const {
  if (points_.empty()) return std::nullopt;
  if (index_->scan) {
    const detail::ScanResult r = detail::ScanNearest(
        index_->columns, query.x(), query.y(), query.z(), std::numeric_limits<float>::infinity());
    if (r.index >= 0) return Neighbour{static_cast<std::uint32_t>(r.index), r.squared_distance};
  }
  std::uint32_t index = 0;
  float d2 = 0.F;
  nanoflann::KNNResultSet<float, std::uint32_t> result(1);
  result.init(&index, &d2);
  index_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  return Neighbour{index, d2};
}

std::optional<Neighbour> PointKdTree::NearestWithin(const Eigen::Vector3f& query,
                                                    float max_squared_distance) const {
  if (points_.empty() || !(max_squared_distance >= 0.F)) return std::nullopt;
  const float bound = std::nextafter(max_squared_distance, std::numeric_limits<float>::infinity());
  if (index_->scan) {
    const detail::ScanResult r =
        detail::ScanNearest(index_->columns, query.x(), query.y(), query.z(), bound);
    if (r.index < 0) return std::nullopt;
    return Neighbour{static_cast<std::uint32_t>(r.index), r.squared_distance};
  }
  std::uint32_t index = 0;
  float d2 = 0.F;
  nanoflann::KNNResultSet<float, std::uint32_t> result(1);
  result.init(&index, &d2);
  // The result set's worst distance is the search's pruning bound; nanoflann keeps a point only
  // when it is strictly closer, so the bound is the next float up (inclusive of the bound).
  d2 = bound;
  index_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  if (result.size() == 0) return std::nullopt;
  return Neighbour{index, d2};
}

void PointKdTree::KNearest(const Eigen::Vector3f& query, std::size_t k,
                           std::vector<Neighbour>& out) const {
  out.clear();
  if (points_.empty() || k == 0) return;
  k = std::min(k, points_.size());
  std::vector<std::uint32_t> indices(k);
  std::vector<float> d2(k);
  nanoflann::KNNResultSet<float, std::uint32_t> result(k);
  result.init(indices.data(), d2.data());
  index_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  const std::size_t found = result.size();
  out.reserve(found);
  for (std::size_t i = 0; i < found; ++i) out.push_back({indices[i], d2[i]});
}

void PointKdTree::WithinRadius(const Eigen::Vector3f& query, float radius,
                               std::vector<Neighbour>& out) const {
  out.clear();
  if (points_.empty() || !(radius >= 0.F)) return;
  std::vector<std::pair<std::uint32_t, float>> matches;
  // nanoflann's L2 metrics work on squared distances.
  index_->tree.radiusSearch(query.data(), radius * radius, matches,
                            nanoflann::SearchParams(32, 0.F, true));
  out.reserve(matches.size());
  for (const auto& [i, d2] : matches) out.push_back({i, d2});
}

}  // namespace sgalign

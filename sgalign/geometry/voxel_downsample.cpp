#include "sgalign/geometry/voxel_downsample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace sgalign {

namespace {

// The centroid of each run of equal keys of `sorted` (by key, then index), in that order.
template <typename Entry>
void AppendCentroids(std::span<const Eigen::Vector3f> points, std::vector<Entry>& sorted,
                     std::vector<Eigen::Vector3f>* out) {
  std::sort(sorted.begin(), sorted.end(), [](const Entry& a, const Entry& b) {
    return a.key != b.key ? a.key < b.key : a.index < b.index;
  });
  for (std::size_t begin = 0; begin < sorted.size();) {
    std::size_t end = begin;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (end < sorted.size() && sorted[end].key == sorted[begin].key) {
      const Eigen::Vector3f& p = points[sorted[end].index];
      sum += p.cast<double>();
      ++end;
    }
    out->push_back((sum / static_cast<double>(end - begin)).cast<float>());
    begin = end;
  }
}

}  // namespace

std::vector<Eigen::Vector3f> VoxelDownsample(std::span<const Eigen::Vector3f> points,
                                             float voxel_size) {
  std::vector<Eigen::Vector3f> out;
  if (!(voxel_size > 0.F)) {
    for (const auto& p : points)
      if (p.allFinite()) out.push_back(p);
    return out;
  }
  struct Entry {
    std::array<std::int64_t, 3> key;
    std::uint32_t index;
  };
  std::vector<Entry> entries;
  entries.reserve(points.size());
  const double inv = 1.0 / static_cast<double>(voxel_size);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (!p.allFinite()) continue;
    entries.push_back({{static_cast<std::int64_t>(std::floor(p.x() * inv)),
                        static_cast<std::int64_t>(std::floor(p.y() * inv)),
                        static_cast<std::int64_t>(std::floor(p.z() * inv))},
                       static_cast<std::uint32_t>(i)});
  }
  // Sorting by (key, index) makes the summation order, hence the centroids, deterministic.
  // Where every axis' cells span fewer than 2^21 values (100 km at 5 cm), the key packs into
  // one integer with the same order, which sorts faster.
  std::array<std::int64_t, 3> low{};
  std::array<std::int64_t, 3> high{};
  if (!entries.empty()) low = high = entries.front().key;
  for (const Entry& e : entries) {
    for (std::size_t a = 0; a < 3; ++a) {
      low[a] = std::min(low[a], e.key[a]);
      high[a] = std::max(high[a], e.key[a]);
    }
  }
  constexpr std::int64_t kSpan = std::int64_t{1} << 21;
  if (high[0] - low[0] >= kSpan || high[1] - low[1] >= kSpan || high[2] - low[2] >= kSpan) {
    AppendCentroids(points, entries, &out);
    return out;
  }
  struct Packed {
    std::uint64_t key;
    std::uint32_t index;
  };
  std::vector<Packed> packed;
  packed.reserve(entries.size());
  for (const Entry& e : entries) {
    packed.push_back({(static_cast<std::uint64_t>(e.key[0] - low[0]) << 42) |
                          (static_cast<std::uint64_t>(e.key[1] - low[1]) << 21) |
                          static_cast<std::uint64_t>(e.key[2] - low[2]),
                      e.index});
  }
  AppendCentroids(points, packed, &out);
  return out;
}

std::vector<Eigen::Vector3f> SpreadSubsample(std::span<const Eigen::Vector3f> points,
                                             std::size_t max_points) {
  const std::size_t n = points.size();
  if (n <= max_points) return {points.begin(), points.end()};
  // 1 / golden ratio^2 = 2 - golden ratio: the Weyl sequence i * step / n then fills [0, 1)
  // as evenly as any rotation can.
  constexpr double kFraction = 0.3819660112501051;
  auto step = static_cast<std::size_t>(std::llround(kFraction * static_cast<double>(n)));
  step = std::max<std::size_t>(step, 1);
  while (std::gcd(step, n) != 1) ++step;
  std::vector<std::size_t> picked(max_points);
  for (std::size_t i = 0; i < max_points; ++i) picked[i] = (i * step) % n;
  std::sort(picked.begin(), picked.end());
  std::vector<Eigen::Vector3f> out;
  out.reserve(max_points);
  for (std::size_t i : picked) out.push_back(points[i]);
  return out;
}

}  // namespace sgalign

#include "sgalign/geometry/voxel_downsample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace sgalign {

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
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.key != b.key ? a.key < b.key : a.index < b.index;
  });
  for (std::size_t begin = 0; begin < entries.size();) {
    std::size_t end = begin;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (end < entries.size() && entries[end].key == entries[begin].key) {
      sum += points[entries[end].index].cast<double>();
      ++end;
    }
    out.push_back((sum / static_cast<double>(end - begin)).cast<float>());
    begin = end;
  }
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

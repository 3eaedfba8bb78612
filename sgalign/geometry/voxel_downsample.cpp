#include "sgalign/geometry/voxel_downsample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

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

}  // namespace sgalign

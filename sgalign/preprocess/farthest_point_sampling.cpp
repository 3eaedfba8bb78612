#include "sgalign/preprocess/farthest_point_sampling.h"

#include <cstddef>
#include <limits>

#include "sgalign/preprocess/deterministic_random.h"
#include "sgalign/preprocess/fps_kernel.h"

namespace sgalign {
namespace {

constexpr float kChosen = -1.0F;  // dist value of a chosen point (below any squared distance)

// Appends `count` FPS indices to `out`, starting with `first`; count <= n.
void AppendFarthestPoints(const detail::FpsCloud& cloud, std::int32_t first, std::int32_t count,
                          std::vector<float>& dist, std::vector<std::int32_t>& out) {
  dist.assign(static_cast<std::size_t>(cloud.n), std::numeric_limits<float>::infinity());
  std::int32_t chosen = first;
  dist[static_cast<std::size_t>(chosen)] = kChosen;
  out.push_back(chosen);
  for (std::int32_t k = 1; k < count; ++k) {
    std::int32_t next = detail::UpdateDistancesAndFindFarthest(cloud, chosen, dist.data());
    if (next < 0) {
      // Only with non-finite coordinates: take the lowest unchosen index so the result stays a
      // set of distinct valid indices.
      next = 0;
      while (dist[static_cast<std::size_t>(next)] == kChosen) ++next;
    }
    chosen = next;
    dist[static_cast<std::size_t>(chosen)] = kChosen;
    out.push_back(chosen);
  }
}

}  // namespace

StatusOr<std::vector<std::int32_t>> FarthestPointSample(std::span<const Eigen::Vector3f> points,
                                                        int num_samples, std::uint64_t seed) {
  if (points.empty()) return InvalidArgument("farthest point sampling: no points");
  if (num_samples < 1) {
    return InvalidArgument("farthest point sampling: {} samples requested (need >= 1)",
                           num_samples);
  }
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    return InvalidArgument("farthest point sampling: {} points exceed the int32 index range",
                           points.size());
  }
  const auto n = static_cast<std::int32_t>(points.size());

  // Structure of arrays: three contiguous coordinate arrays for the vectorised kernel.
  std::vector<float> xyz(3 * points.size());
  float* xs = xyz.data();
  float* ys = xs + n;
  float* zs = ys + n;
  for (std::int32_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[static_cast<std::size_t>(i)];
    xs[i] = p.x();
    ys[i] = p.y();
    zs[i] = p.z();
  }
  const detail::FpsCloud cloud{xs, ys, zs, n};

  SplitMix64 rng(seed);
  const auto first = static_cast<std::int32_t>(rng.Below(static_cast<std::uint64_t>(n)));
  const std::int32_t ordered = n < num_samples ? n : num_samples;

  std::vector<std::int32_t> indices;
  indices.reserve(static_cast<std::size_t>(num_samples));
  std::vector<float> dist;
  AppendFarthestPoints(cloud, first, ordered, dist, indices);
  // With replacement: random repeats after every point has been taken once.
  for (std::int32_t k = ordered; k < num_samples; ++k) {
    indices.push_back(static_cast<std::int32_t>(rng.Below(static_cast<std::uint64_t>(n))));
  }
  return indices;
}

}  // namespace sgalign

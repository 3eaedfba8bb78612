#include "sgalign/generator/capture.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "sgalign/generator/catalogue.h"

namespace sgalign::generator {

Capture CaptureSubscene(const Room& room, const Eigen::Isometry3f& scan_from_room,
                        const ScanSamplingParams& sampling, const ScanCloud& scan_cloud,
                        const PointKdTree& scan_tree, const SubsceneCut& cut,
                        const CaptureParams& params, Rng& rng) {
  Capture out;
  const std::size_t n = scan_cloud.points.size();
  if (cut.points.empty() || n == 0) return out;
  std::vector<std::uint8_t> seen(n, 0);
  std::unordered_set<std::int32_t> seen_ids;
  for (std::uint32_t i : cut.points) {
    seen[i] = 1;
    seen_ids.insert(scan_cloud.object_ids[i]);
  }

  // Fresh samples of every surface the cut touched, kept where the mesh vertex under them was
  // seen. Objects in room order, then the clutter: the draws are deterministic.
  struct Fresh {
    Eigen::Vector3f xyz;
    Rgb rgb;
    std::uint32_t vertex;
    std::int32_t id;
  };
  std::vector<Fresh> fresh;
  const std::vector<SolidBlock> solids = SolidBlocks(room, sampling.carve_margin);
  std::vector<SurfaceSample> samples;
  auto take = [&](std::int32_t id, const std::vector<Primitive>& parts,
                  const Eigen::Isometry3f& pose, SamplingParams sp) {
    sp.density *= params.density_scale *
                  static_cast<float>(std::exp(params.object_density_log_sigma * rng.Normal()));
    samples.clear();
    SampleVisibleSurface(parts, pose, sp, solids, id, sampling.carve_margin, rng, samples);
    for (const SurfaceSample& s : samples) {
      const Eigen::Vector3f p = scan_from_room * s.xyz;
      const auto nearest = scan_tree.Nearest(p);
      if (!nearest || seen[nearest->index] == 0) continue;
      fresh.push_back({p, s.rgb, nearest->index, id});
    }
  };
  for (const PlacedObject& o : room.objects) {
    if (seen_ids.count(o.id) == 0) continue;
    take(o.id, o.design->parts, o.pose,
         ObjectSampling(o.design->parts, IsStructural(o.design->label), o.design->small, sampling));
  }
  if (seen_ids.count(0) != 0) {
    for (const ClutterPiece& c : room.clutter) {
      take(0, c.parts, c.pose, ObjectSampling(c.parts, false, false, sampling));
    }
  }
  if (fresh.empty()) return out;

  // The stored points: draws with replacement from the fresh samples.
  const auto draws = static_cast<std::size_t>(
      std::lround(params.draws_per_sample * static_cast<double>(fresh.size())));
  std::vector<std::uint32_t> picked(draws);
  for (std::uint32_t& k : picked) k = static_cast<std::uint32_t>(rng.Index(fresh.size()));
  std::sort(picked.begin(), picked.end(), [&fresh](std::uint32_t a, std::uint32_t b) {
    return fresh[a].vertex != fresh[b].vertex ? fresh[a].vertex < fresh[b].vertex : a < b;
  });
  out.cloud.points.xyz.reserve(draws);
  out.cloud.points.rgb.reserve(draws);
  out.cloud.object_ids.reserve(draws);
  out.scan_vertex.reserve(draws);
  for (std::uint32_t k : picked) {
    out.cloud.points.xyz.push_back(fresh[k].xyz);
    out.cloud.points.rgb.push_back(fresh[k].rgb);
    out.cloud.object_ids.push_back(fresh[k].id);
    out.scan_vertex.push_back(fresh[k].vertex);
  }
  return out;
}

}  // namespace sgalign::generator

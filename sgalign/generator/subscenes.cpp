#include "sgalign/generator/subscenes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <unordered_map>

namespace sgalign::generator {

std::vector<SubsceneCut> CutSubscenes(const std::vector<Eigen::Vector3f>& scan_points,
                                      const std::vector<Eigen::Isometry3f>& trajectory,
                                      const PinholeCamera& camera, const DepthTestParams& depth,
                                      const SubsceneParams& params, Rng& rng) {
  std::vector<SubsceneCut> cuts;
  if (scan_points.empty()) return cuts;
  DepthBuffer buffer(scan_points);
  std::vector<std::uint8_t> mask(scan_points.size(), 0);
  std::size_t count = 0;
  auto draw_target = [&] {
    const double f = rng.Uniform(params.min_fraction, params.max_fraction);
    return static_cast<std::size_t>(f * static_cast<double>(scan_points.size()));
  };
  std::size_t target = draw_target();
  int first = 0;
  for (int frame = 0; frame < static_cast<int>(trajectory.size()); ++frame) {
    count += buffer.MarkVisible(trajectory[static_cast<std::size_t>(frame)], camera, depth, mask, rng.NextU64());
    if (count < target) continue;
    SubsceneCut cut;
    cut.index = static_cast<int>(cuts.size());
    cut.first_frame = first;
    cut.last_frame = frame;
    cut.points.reserve(count);
    for (std::size_t i = 0; i < mask.size(); ++i) {
      if (mask[i]) cut.points.push_back(static_cast<std::uint32_t>(i));
    }
    cuts.push_back(std::move(cut));
    if (static_cast<int>(cuts.size()) >= params.max_candidates) break;
    std::fill(mask.begin(), mask.end(), 0);
    count = 0;
    first = frame + 1;
    target = draw_target();
  }
  return cuts;
}

void MakeObjectsPartial(SubsceneCut& cut, const std::vector<Eigen::Vector3f>& scan_points,
                        const std::vector<std::int32_t>& point_object, const SubsceneParams& params,
                        Rng& rng) {
  if (params.partial_object_probability <= 0.0 || cut.points.empty()) return;
  // The cut's points per object, objects in id order (deterministic draws).
  std::map<std::int32_t, std::vector<std::uint32_t>> by_object;
  for (std::uint32_t i : cut.points) {
    if (point_object[i] != 0) by_object[point_object[i]].push_back(i);
  }
  std::vector<std::uint8_t> drop(scan_points.size(), 0);
  bool any = false;
  for (const auto& [id, indices] : by_object) {
    if (indices.size() < 2 || !rng.Bernoulli(params.partial_object_probability)) continue;
    // Mostly horizontal directions: a walk passes objects from one side.
    Eigen::Vector3f dir(static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
                        0.3F * static_cast<float>(rng.Normal()));
    if (dir.norm() < 1e-6F) dir = Eigen::Vector3f::UnitX();
    dir.normalize();
    const double keep = params.partial_keep_min *
                        std::pow(params.partial_keep_max / params.partial_keep_min, rng.Uniform(0.0, 1.0));
    std::vector<float> proj;
    proj.reserve(indices.size());
    for (std::uint32_t i : indices) proj.push_back(dir.dot(scan_points[i]));
    std::vector<float> sorted = proj;
    const std::size_t k = std::min(sorted.size() - 1,
                                   static_cast<std::size_t>(keep * static_cast<double>(sorted.size())));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    const float threshold = sorted[k];
    for (std::size_t j = 0; j < indices.size(); ++j) {
      if (proj[j] >= threshold) {
        drop[indices[j]] = 1;
        any = true;
      }
    }
  }
  if (any) std::erase_if(cut.points, [&drop](std::uint32_t i) { return drop[i] != 0; });
}

SceneGraph SubsceneGraph(const SceneGraph& scan, ScanCloud visible, const std::string& id,
                         const SubsceneParams& params) {
  SceneGraph out;
  out.scene_id = id;
  std::unordered_map<std::int32_t, std::size_t> index;
  for (std::size_t i = 0; i < scan.objects.size(); ++i) index[scan.objects[i].id] = i;
  std::vector<PointCloud> per_object(scan.objects.size());
  for (std::size_t p = 0; p < visible.points.size(); ++p) {
    auto it = index.find(visible.object_ids[p]);
    if (it == index.end()) continue;
    PointCloud& pc = per_object[it->second];
    pc.xyz.push_back(visible.points.xyz[p]);
    if (visible.points.has_color()) pc.rgb.push_back(visible.points.rgb[p]);
  }
  std::unordered_map<std::int32_t, std::size_t> counts;
  for (std::size_t i = 0; i < scan.objects.size(); ++i) {
    if (static_cast<int>(per_object[i].size()) < params.min_listed_points) continue;
    SceneObject obj = scan.objects[i];
    obj.points = std::move(per_object[i]);
    counts[obj.id] = obj.points.size();
    out.objects.push_back(std::move(obj));
  }
  for (const Relationship& r : scan.relationships) {
    auto a = counts.find(r.subject_id);
    auto b = counts.find(r.object_id);
    if (a == counts.end() || b == counts.end()) continue;
    if (static_cast<int>(a->second) >= params.min_object_points &&
        static_cast<int>(b->second) >= params.min_object_points) {
      out.relationships.push_back(r);
    }
  }
  out.scan_cloud = std::move(visible);
  return out;
}

std::vector<std::int32_t> PresentObjects(const SceneGraph& graph, int min_points) {
  std::vector<std::int32_t> ids;
  for (const SceneObject& o : graph.objects) {
    if (static_cast<int>(o.points.size()) >= min_points) ids.push_back(o.id);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

double Overlap(const std::vector<std::uint32_t>& src, const std::vector<std::uint32_t>& ref) {
  if (src.empty()) return 0.0;
  std::size_t common = 0;
  std::size_t i = 0;
  std::size_t j = 0;
  while (i < src.size() && j < ref.size()) {
    if (src[i] < ref[j]) {
      ++i;
    } else if (ref[j] < src[i]) {
      ++j;
    } else {
      ++common;
      ++i;
      ++j;
    }
  }
  return static_cast<double>(common) / static_cast<double>(src.size());
}

std::vector<SubscenePairInfo> FindPairs(const std::vector<SubsceneCut>& cuts,
                                        const std::vector<SceneGraph>& graphs,
                                        const SubsceneParams& params) {
  std::vector<SubscenePairInfo> pairs;
  std::vector<std::vector<std::int32_t>> present;
  for (const auto& g : graphs) present.push_back(PresentObjects(g, params.min_object_points));
  for (std::size_t i = 0; i < cuts.size(); ++i) {
    for (std::size_t j = i + 1; j < cuts.size(); ++j) {
      const double overlap = Overlap(cuts[i].points, cuts[j].points);
      if (overlap < params.min_overlap || overlap > params.max_overlap) continue;
      SubscenePairInfo pair;
      pair.src = i;
      pair.ref = j;
      pair.overlap = overlap;
      std::set_intersection(present[i].begin(), present[i].end(), present[j].begin(),
                            present[j].end(), std::back_inserter(pair.anchor_ids));
      if (pair.anchor_ids.empty()) continue;
      pairs.push_back(std::move(pair));
    }
  }
  return pairs;
}

Eigen::Matrix4f RandomRigidTransform(const MoveParams& params, Rng& rng) {
  const float yaw = rng.UniformF(0.0F, 2.0F * std::numbers::pi_v<float>);
  Eigen::Matrix3f r = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  if (rng.Bernoulli(params.tilt_probability)) {
    const float axis_angle = rng.UniformF(0.0F, 2.0F * std::numbers::pi_v<float>);
    const Eigen::Vector3f axis(std::cos(axis_angle), std::sin(axis_angle), 0.0F);
    r = Eigen::AngleAxisf(rng.UniformF(0.0F, params.max_tilt), axis).toRotationMatrix() * r;
  }
  Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
  t.topLeftCorner<3, 3>() = r;
  t(0, 3) = rng.UniformF(-params.max_translation, params.max_translation);
  t(1, 3) = rng.UniformF(-params.max_translation, params.max_translation);
  t(2, 3) = rng.UniformF(-params.max_vertical, params.max_vertical);
  return t;
}

}  // namespace sgalign::generator

#include "sgalign/generator/scan_sampling.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <span>

#include <fmt/format.h>

#include "sgalign/generator/catalogue.h"
#include "sgalign/generator/shapes.h"

namespace sgalign::generator {
namespace {

// Interleaves the bits of three 10-bit voxel coordinates (Morton order).
std::uint32_t Morton3(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  auto spread = [](std::uint32_t v) {
    v &= 0x3FF;
    v = (v | (v << 16)) & 0x030000FF;
    v = (v | (v << 8)) & 0x0300F00F;
    v = (v | (v << 4)) & 0x030C30C3;
    v = (v | (v << 2)) & 0x09249249;
    return v;
  };
  return spread(x) | (spread(y) << 1) | (spread(z) << 2);
}

// Orders an object's samples along a space-filling curve (10 cm voxels), as the vertices of a
// mesh are spatially coherent; consecutive points then form compact chunks for frustum culling.
void SortSpatially(std::vector<SurfaceSample>& samples) {
  if (samples.empty()) return;
  Eigen::Vector3f lo = samples.front().xyz;
  for (const auto& s : samples) lo = lo.cwiseMin(s.xyz);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> keys(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3f v = (samples[i].xyz - lo) / 0.1F;
    keys[i] = {Morton3(static_cast<std::uint32_t>(v.x()), static_cast<std::uint32_t>(v.y()),
                       static_cast<std::uint32_t>(v.z())),
               static_cast<std::uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<SurfaceSample> sorted;
  sorted.reserve(samples.size());
  for (const auto& k : keys) sorted.push_back(samples[k.second]);
  samples.swap(sorted);
}

// The annotator of one scan. An annotator describes the objects of one label alike: whether a
// word of the design is written down is decided once per (label, kind, word) and scan, so that
// identical copies get identical bags, as in 3DSSG. Some objects get no word at all.
class Annotator {
 public:
  explicit Annotator(const ScanSamplingParams& params) : params_(params) {}

  AttributeMap Annotate(const std::string& label, const AttributeMap& words, Rng& rng) {
    AttributeMap out;
    if (rng.Bernoulli(params_.empty_annotation)) return out;
    const std::span<const ColorWord> colors = ColorWords();
    for (const auto& [kind, list] : words) {
      for (const std::string& w : list) {
        auto [it, fresh] = written_.try_emplace(label + "|" + kind + "|" + w, false);
        if (fresh) it->second = !rng.Bernoulli(params_.attribute_drop);
        if (!it->second) continue;
        std::string word = w;
        if (kind == "color" && rng.Bernoulli(params_.attribute_color_confusion)) {
          const std::string_view other = colors[rng.Index(colors.size())].word;
          if (other != word) word = std::string(other);
        }
        std::vector<std::string>& dest = out[kind];
        if (std::find(dest.begin(), dest.end(), word) == dest.end()) dest.push_back(word);
      }
    }
    std::erase_if(out, [](const auto& entry) { return entry.second.empty(); });
    return out;
  }

 private:
  const ScanSamplingParams& params_;
  std::map<std::string, bool> written_;
};

}  // namespace

std::string InstanceColor(std::int32_t id) {
  // Golden-ratio hue steps from the id, full saturation-ish, like 3RScan's distinct instance
  // colours.
  const double h = std::fmod(0.13 + 0.618033988749895 * static_cast<double>(id), 1.0);
  const double s = 0.55;
  const double v = 0.9;
  const int i = static_cast<int>(h * 6.0);
  const double f = h * 6.0 - i;
  const double p = v * (1 - s);
  const double q = v * (1 - f * s);
  const double t = v * (1 - (1 - f) * s);
  double r = 0, g = 0, b = 0;
  switch (i % 6) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  return fmt::format("#{:02x}{:02x}{:02x}", static_cast<int>(r * 255), static_cast<int>(g * 255),
                     static_cast<int>(b * 255));
}

std::vector<SolidBlock> SolidBlocks(const Room& room, float carve_margin) {
  std::vector<SolidBlock> solids;
  auto add = [&](std::int32_t owner, const std::vector<Primitive>& parts, const Eigen::Isometry3f& pose) {
    for (const Primitive& part : parts) {
      if (!part.solid || part.kind != PrimitiveKind::kBox) continue;
      SolidBlock s;
      s.owner = owner;
      s.box = PrimitiveBox(part, pose);
      s.bounds = s.box.Bounds();
      s.bounds.min().array() -= carve_margin;
      s.bounds.max().array() += carve_margin;
      solids.push_back(s);
    }
  };
  for (const PlacedObject& o : room.objects) add(o.id, o.design->parts, o.pose);
  for (const ClutterPiece& c : room.clutter) add(0, c.parts, c.pose);
  return solids;
}

SamplingParams ObjectSampling(const std::vector<Primitive>& parts, bool structural, bool small,
                              const ScanSamplingParams& params) {
  SamplingParams sp;
  float area = 0.0F;
  for (const Primitive& part : parts) area += part.Area() * part.density_scale;
  area = std::max(area, 0.01F);
  sp.density = params.vertices_per_m2 * std::pow(area, params.area_exponent - 1.0F) *
               (structural ? params.structure_factor : 1.0F);
  sp.position_noise = params.position_noise;
  if (small) {
    sp.density *= params.small_object_density;
    sp.position_noise *= params.small_object_noise;
  }
  sp.brightness = params.brightness;
  return sp;
}

void SampleVisibleSurface(const std::vector<Primitive>& parts, const Eigen::Isometry3f& pose,
                          const SamplingParams& sampling, const std::vector<SolidBlock>& solids,
                          std::int32_t owner, float carve_margin, Rng& rng,
                          std::vector<SurfaceSample>& out) {
  std::vector<SurfaceSample> samples;
  SampleSurface(parts, pose, sampling, rng, samples);
  for (const SurfaceSample& s : samples) {
    bool hidden = false;
    for (const SolidBlock& sb : solids) {
      if (sb.owner == owner || !sb.bounds.contains(s.xyz)) continue;
      if (sb.box.Contains(s.xyz, carve_margin)) {
        hidden = true;
        break;
      }
    }
    if (!hidden) out.push_back(s);
  }
}

SceneGraph SampleScan(const std::string& scan_id, const Room& room,
                      const Eigen::Isometry3f& scan_from_room,
                      const std::vector<Relationship>& relationships,
                      const ScanSamplingParams& params, Rng& rng) {
  const std::vector<SolidBlock> solids = SolidBlocks(room, params.carve_margin);
  SceneGraph graph;
  graph.scene_id = scan_id;
  graph.relationships = relationships;
  ScanCloud cloud;
  Annotator annotator(params);
  std::vector<SurfaceSample> samples;
  auto append = [&](std::int32_t id, PointCloud* points) {
    for (const SurfaceSample& s : samples) {
      const Eigen::Vector3f p = scan_from_room * s.xyz;
      if (points != nullptr) {
        points->xyz.push_back(p);
        points->rgb.push_back(s.rgb);
      }
      cloud.points.xyz.push_back(p);
      cloud.points.rgb.push_back(s.rgb);
      cloud.object_ids.push_back(id);
    }
  };
  for (const PlacedObject& o : room.objects) {
    const LabelInfo& info = Info(o.label);
    SceneObject obj;
    obj.id = o.id;
    obj.label = std::string(info.name);
    obj.attributes = annotator.Annotate(obj.label, o.design->attributes, rng);
    obj.global_id = info.global_id;
    obj.nyu40 = info.nyu40;
    obj.eigen13 = info.eigen13;
    obj.rio27 = info.rio27;
    obj.ply_color = InstanceColor(o.id);

    SamplingParams sp = ObjectSampling(o.design->parts, IsStructural(o.design->label), o.design->small, params);
    for (int attempt = 0; attempt < 4; ++attempt) {
      samples.clear();
      SampleVisibleSurface(o.design->parts, o.pose, sp, solids, o.id, params.carve_margin, rng, samples);
      if (static_cast<int>(samples.size()) >= params.min_points_per_object) break;
      sp.density *= 2.5F;
    }
    SortSpatially(samples);
    obj.points.xyz.reserve(samples.size());
    obj.points.rgb.reserve(samples.size());
    append(o.id, &obj.points);
    if (obj.points.empty()) continue;  // hidden completely: not part of the scan
    graph.objects.push_back(std::move(obj));
  }
  for (const ClutterPiece& c : room.clutter) {
    samples.clear();
    const SamplingParams sp = ObjectSampling(c.parts, false, false, params);
    SampleVisibleSurface(c.parts, c.pose, sp, solids, 0, params.carve_margin, rng, samples);
    SortSpatially(samples);
    append(0, nullptr);
  }
  graph.scan_cloud = std::move(cloud);
  // Relationships of objects that got no points are not part of the scan either.
  std::vector<std::int32_t> ids;
  for (const SceneObject& o : graph.objects) ids.push_back(o.id);
  std::sort(ids.begin(), ids.end());
  auto known = [&ids](std::int32_t id) { return std::binary_search(ids.begin(), ids.end(), id); };
  std::erase_if(graph.relationships, [&](const Relationship& r) {
    return !known(r.subject_id) || !known(r.object_id);
  });
  return graph;
}

}  // namespace sgalign::generator

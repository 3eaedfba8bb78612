#include "proto/scene_graph_proto.h"

#include <cstdint>
#include <string>
#include <utility>

namespace sgalign {
namespace {

Status CloudFromProto(const v1::PointCloud& proto, const std::string& where, PointCloud* out) {
  if (proto.xyz_size() % 3 != 0) {
    return InvalidArgument("{}: xyz has {} values, not a multiple of 3", where, proto.xyz_size());
  }
  const int n = proto.xyz_size() / 3;
  if (!proto.rgb().empty() && proto.rgb().size() != static_cast<std::size_t>(n) * 3) {
    return InvalidArgument("{}: rgb has {} bytes for {} points (want 3 per point)", where,
                           proto.rgb().size(), n);
  }
  out->xyz.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    out->xyz[static_cast<std::size_t>(i)] =
        Eigen::Vector3f(proto.xyz(3 * i), proto.xyz(3 * i + 1), proto.xyz(3 * i + 2));
  }
  if (!proto.rgb().empty()) {
    out->rgb.resize(static_cast<std::size_t>(n));
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(proto.rgb().data());
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      out->rgb[i] = {bytes[3 * i], bytes[3 * i + 1], bytes[3 * i + 2]};
    }
  }
  return Status::Ok();
}

void CloudToProto(const PointCloud& cloud, v1::PointCloud* proto) {
  proto->mutable_xyz()->Reserve(static_cast<int>(cloud.xyz.size() * 3));
  for (const Eigen::Vector3f& p : cloud.xyz) {
    proto->add_xyz(p.x());
    proto->add_xyz(p.y());
    proto->add_xyz(p.z());
  }
  if (cloud.has_color()) {
    std::string rgb(cloud.rgb.size() * 3, '\0');
    for (std::size_t i = 0; i < cloud.rgb.size(); ++i) {
      for (std::size_t k = 0; k < 3; ++k) rgb[3 * i + k] = static_cast<char>(cloud.rgb[i][k]);
    }
    proto->set_rgb(std::move(rgb));
  }
}

}  // namespace

StatusOr<SceneGraph> SceneFromProto(const v1::SceneGraph& proto) {
  SceneGraph scene;
  scene.scene_id = proto.scene_id();
  scene.objects.resize(static_cast<std::size_t>(proto.objects_size()));
  for (int i = 0; i < proto.objects_size(); ++i) {
    const v1::SceneObject& po = proto.objects(i);
    SceneObject& o = scene.objects[static_cast<std::size_t>(i)];
    const std::string where = "object " + std::to_string(po.id());
    o.id = po.id();
    o.label = po.label();
    for (const v1::AttributeWords& a : po.attributes()) {
      auto [it, inserted] = o.attributes.try_emplace(a.kind());
      if (!inserted) {
        return InvalidArgument("scene {}: {}: attribute kind '{}' given twice", proto.scene_id(),
                               where, a.kind());
      }
      it->second.assign(a.words().begin(), a.words().end());
    }
    Status s = CloudFromProto(po.points(), where, &o.points);
    if (!s.ok()) return s.WithContext("scene " + proto.scene_id());
    o.global_id = po.global_id();
    o.nyu40 = po.nyu40();
    o.eigen13 = po.eigen13();
    o.rio27 = po.rio27();
    o.ply_color = po.ply_color();
    o.affordances.assign(po.affordances().begin(), po.affordances().end());
    const auto vec = [](const v1::Vector3& v) { return Eigen::Vector3f(v.x(), v.y(), v.z()); };
    if (po.has_centroid()) o.centroid = vec(po.centroid());
    if (po.has_box()) {
      ObjectBox& b = o.box.emplace();
      b.centre = vec(po.box().centre());
      b.size = vec(po.box().size());
      const auto& r = po.box().rotation();
      if (r.size() == 9) {
        for (int k = 0; k < 9; ++k) b.rotation(k / 3, k % 3) = r[k];
      } else if (!r.empty()) {
        return InvalidArgument("scene {}: {}: box rotation has {} values (want 9 or none)",
                               proto.scene_id(), where, r.size());
      }
    }
  }
  scene.relationships.reserve(static_cast<std::size_t>(proto.relationships_size()));
  for (const v1::Relationship& pr : proto.relationships()) {
    scene.relationships.push_back({pr.subject_id(), pr.object_id(), pr.predicate()});
  }
  if (proto.has_scan_cloud()) {
    ScanCloud scan;
    Status s = CloudFromProto(proto.scan_cloud().points(), "scan cloud", &scan.points);
    if (!s.ok()) return s.WithContext("scene " + proto.scene_id());
    scan.object_ids.assign(proto.scan_cloud().object_ids().begin(),
                           proto.scan_cloud().object_ids().end());
    scene.scan_cloud = std::move(scan);
  }
  return scene;
}

void SceneToProto(const SceneGraph& scene, v1::SceneGraph* proto) {
  proto->Clear();
  proto->set_scene_id(scene.scene_id);
  for (const SceneObject& o : scene.objects) {
    v1::SceneObject* po = proto->add_objects();
    po->set_id(o.id);
    po->set_label(o.label);
    for (const auto& [kind, words] : o.attributes) {
      v1::AttributeWords* a = po->add_attributes();
      a->set_kind(kind);
      for (const std::string& w : words) a->add_words(w);
    }
    CloudToProto(o.points, po->mutable_points());
    po->set_global_id(o.global_id);
    po->set_nyu40(o.nyu40);
    po->set_eigen13(o.eigen13);
    po->set_rio27(o.rio27);
    po->set_ply_color(o.ply_color);
    for (const std::string& a : o.affordances) po->add_affordances(a);
    const auto set = [](const Eigen::Vector3f& v, v1::Vector3* out) {
      out->set_x(v.x());
      out->set_y(v.y());
      out->set_z(v.z());
    };
    if (o.centroid) set(*o.centroid, po->mutable_centroid());
    if (o.box) {
      v1::OrientedBox* b = po->mutable_box();
      set(o.box->centre, b->mutable_centre());
      set(o.box->size, b->mutable_size());
      for (int k = 0; k < 9; ++k) b->add_rotation(o.box->rotation(k / 3, k % 3));
    }
  }
  for (const Relationship& r : scene.relationships) {
    v1::Relationship* pr = proto->add_relationships();
    pr->set_subject_id(r.subject_id);
    pr->set_object_id(r.object_id);
    pr->set_predicate(r.predicate);
  }
  if (scene.scan_cloud) {
    CloudToProto(scene.scan_cloud->points, proto->mutable_scan_cloud()->mutable_points());
    for (std::int32_t id : scene.scan_cloud->object_ids) {
      proto->mutable_scan_cloud()->add_object_ids(id);
    }
  }
}

}  // namespace sgalign

#include "service/api/scene_codec.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <set>
#include <tuple>

#include <openssl/evp.h>

namespace sgalign::service {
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

// Little-endian, length-prefixed writer of the canonical encoding.
class CanonicalWriter {
 public:
  void U32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) out_.push_back(static_cast<char>((v >> (8 * k)) & 0xFFU));
  }
  void U64(std::uint64_t v) {
    for (int k = 0; k < 8; ++k) out_.push_back(static_cast<char>((v >> (8 * k)) & 0xFFU));
  }
  void I32(std::int32_t v) { U32(static_cast<std::uint32_t>(v)); }
  void F32(float v) { U32(std::bit_cast<std::uint32_t>(v)); }
  void Str(const std::string& s) {
    U64(s.size());
    out_ += s;
  }
  void Cloud(const PointCloud& c) {
    U64(c.xyz.size());
    for (const Eigen::Vector3f& p : c.xyz) {
      F32(p.x());
      F32(p.y());
      F32(p.z());
    }
    U64(c.rgb.size());
    for (const Rgb& rgb : c.rgb) {
      for (std::uint8_t v : rgb) out_.push_back(static_cast<char>(v));
    }
  }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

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

void Canonicalize(SceneGraph* scene) {
  std::stable_sort(scene->objects.begin(), scene->objects.end(),
                   [](const SceneObject& a, const SceneObject& b) { return a.id < b.id; });
  std::stable_sort(scene->relationships.begin(), scene->relationships.end(),
                   [](const Relationship& a, const Relationship& b) {
                     return std::tie(a.subject_id, a.object_id, a.predicate) <
                            std::tie(b.subject_id, b.object_id, b.predicate);
                   });
}

std::string CanonicalSceneBytes(const SceneGraph& scene) {
  CanonicalWriter w;
  w.Str("sgalign.scene.v1");
  w.Str(scene.scene_id);
  w.U64(scene.objects.size());
  for (const SceneObject& o : scene.objects) {
    w.I32(o.id);
    w.Str(o.label);
    w.U64(o.attributes.size());
    for (const auto& [kind, words] : o.attributes) {
      w.Str(kind);
      w.U64(words.size());
      for (const std::string& word : words) w.Str(word);
    }
    w.Cloud(o.points);
    w.I32(o.global_id);
    w.I32(o.nyu40);
    w.I32(o.eigen13);
    w.I32(o.rio27);
    w.Str(o.ply_color);
    w.U64(o.affordances.size());
    for (const std::string& a : o.affordances) w.Str(a);
  }
  w.U64(scene.relationships.size());
  for (const Relationship& r : scene.relationships) {
    w.I32(r.subject_id);
    w.I32(r.object_id);
    w.I32(r.predicate);
  }
  w.U32(scene.scan_cloud ? 1U : 0U);
  if (scene.scan_cloud) {
    w.Cloud(scene.scan_cloud->points);
    w.U64(scene.scan_cloud->object_ids.size());
    for (std::int32_t id : scene.scan_cloud->object_ids) w.I32(id);
  }
  return w.Take();
}

std::string Sha256Hex(std::string_view bytes) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest.data(), &length, EVP_sha256(), nullptr);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) {
    hex.push_back(kHex[digest[i] >> 4U]);
    hex.push_back(kHex[digest[i] & 0xFU]);
  }
  return hex;
}

std::string SceneRefOf(const SceneGraph& scene) {
  return "sha256:" + Sha256Hex(CanonicalSceneBytes(scene));
}

bool IsWellFormedSceneRef(std::string_view ref) {
  constexpr std::string_view kPrefix = "sha256:";
  if (ref.size() != kPrefix.size() + 64 || ref.substr(0, kPrefix.size()) != kPrefix) return false;
  return std::all_of(ref.begin() + static_cast<std::ptrdiff_t>(kPrefix.size()), ref.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

std::string EncodeStoredScene(const SceneGraph& scene) {
  v1::SceneGraph proto;
  SceneToProto(scene, &proto);
  std::string bytes;
  proto.SerializeToString(&bytes);
  return bytes;
}

StatusOr<SceneGraph> DecodeStoredScene(const std::string& bytes) {
  v1::SceneGraph proto;
  if (!proto.ParseFromString(bytes)) return DataLoss("stored scene of {} bytes is corrupt",
                                                     bytes.size());
  return SceneFromProto(proto);
}

}  // namespace sgalign::service

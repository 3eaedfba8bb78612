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

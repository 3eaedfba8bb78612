#include "sgalign/pipeline/feature_cache.h"

#include <cstring>
#include <string_view>

namespace sgalign {
namespace {

class Fnv1a64 {
 public:
  void Bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001b3ULL;
    }
  }
  void String(std::string_view s) {
    const std::uint64_t n = s.size();
    Bytes(&n, sizeof n);
    Bytes(s.data(), s.size());
  }
  template <typename T>
  void Value(const T& v) {
    Bytes(&v, sizeof v);
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace

std::uint64_t SceneFingerprint(const SceneGraph& graph) {
  Fnv1a64 h;
  h.String(graph.scene_id);
  h.Value(graph.objects.size());
  for (const SceneObject& o : graph.objects) {
    h.Value(o.id);
    h.String(o.label);
    for (const auto& [kind, words] : o.attributes) {
      h.String(kind);
      for (const std::string& w : words) h.String(w);
    }
    h.Value(o.points.xyz.size());
    if (!o.points.xyz.empty()) {
      h.Bytes(o.points.xyz.data(), o.points.xyz.size() * sizeof(Eigen::Vector3f));
    }
    // A graph-only object's placement (hashed only when set: scenes with points keep their keys).
    if (o.centroid) {
      h.String("centroid");
      h.Bytes(o.centroid->data(), sizeof(float) * 3);
    }
    if (o.box) {
      h.String("box");
      h.Bytes(o.box->centre.data(), sizeof(float) * 3);
      h.Bytes(o.box->size.data(), sizeof(float) * 3);
      h.Bytes(o.box->rotation.data(), sizeof(float) * 9);
    }
  }
  h.Value(graph.relationships.size());
  for (const Relationship& r : graph.relationships) {
    h.Value(r.subject_id);
    h.Value(r.object_id);
    h.Value(r.predicate);
  }
  return h.value();
}

}  // namespace sgalign

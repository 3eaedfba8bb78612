#include "sgalign/pipeline/feature_cache.h"

#include <cstring>
#include <string_view>

namespace sgalign {
namespace {

// A 64-bit content hash that reads 8-byte words into four independent lanes: a byte-wise hash
// (FNV-1a) is one multiply per byte on a single dependency chain, about 0.3 ms for a sub-scene's
// 20k points, which was most of an overlap check on cached features. Each lane absorbs a word as
// lane = rotl((lane ^ word) * K, 29); the lanes are folded and finished by SplitMix64's
// avalanche. Not a streaming hash (where one call ends changes the value), which is all a key
// needs: the same scene makes the same calls. Not collision-resistant against a chosen input
// (neither was FNV); the cache's exactness is up to a chance collision, 2^-64 per pair.
class ContentHash {
 public:
  void Bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    std::size_t i = 0;
    // The lanes in locals, so that they stay in registers across the loop.
    std::uint64_t l0 = lanes_[0], l1 = lanes_[1], l2 = lanes_[2], l3 = lanes_[3];
    for (; i + 32 <= n; i += 32) {
      l0 = Mix(l0, Word(p + i));
      l1 = Mix(l1, Word(p + i + 8));
      l2 = Mix(l2, Word(p + i + 16));
      l3 = Mix(l3, Word(p + i + 24));
    }
    lanes_[0] = l0;
    lanes_[1] = l1;
    lanes_[2] = l2;
    lanes_[3] = l3;
    for (; i + 8 <= n; i += 8) Absorb(0, Word(p + i));
    if (i < n) {
      std::uint64_t tail = 0;
      std::memcpy(&tail, p + i, n - i);
      Absorb(1, tail ^ (static_cast<std::uint64_t>(n - i) << 56));
    }
  }
  void String(std::string_view s) {
    Value(static_cast<std::uint64_t>(s.size()));
    Bytes(s.data(), s.size());
  }
  template <typename T>
  void Value(const T& v) {
    std::uint64_t word = 0;
    static_assert(sizeof(T) <= sizeof word);
    std::memcpy(&word, &v, sizeof v);
    Absorb(2, word);
  }
  std::uint64_t value() const {
    std::uint64_t h = lanes_[0];
    for (int k = 1; k < 4; ++k) h = Rotl(h, 17) ^ (lanes_[k] * kMultiplier);
    h ^= h >> 30;
    h *= 0xbf58476d1ce4e5b9ULL;
    h ^= h >> 27;
    h *= 0x94d049bb133111ebULL;
    return h ^ (h >> 31);
  }

 private:
  static constexpr std::uint64_t kMultiplier = 0x9E3779B97F4A7C15ULL;
  static std::uint64_t Rotl(std::uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
  static std::uint64_t Word(const unsigned char* p) {
    std::uint64_t w;
    std::memcpy(&w, p, sizeof w);
    return w;
  }
  static std::uint64_t Mix(std::uint64_t lane, std::uint64_t word) {
    return Rotl((lane ^ word) * kMultiplier, 29);
  }
  void Absorb(int lane, std::uint64_t word) { lanes_[lane] = Mix(lanes_[lane], word); }

  std::uint64_t lanes_[4] = {0x243F6A8885A308D3ULL, 0x13198A2E03707344ULL, 0xA4093822299F31D0ULL,
                             0x082EFA98EC4E6C89ULL};
};

}  // namespace

std::uint64_t SceneFingerprint(const SceneGraph& graph) {
  return graph.content_key != 0 ? graph.content_key : ComputeSceneFingerprint(graph);
}

std::uint64_t ComputeSceneFingerprint(const SceneGraph& graph) {
  ContentHash h;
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
  const std::uint64_t key = h.value();
  return key != 0 ? key : 1;  // 0 means "not set" in SceneGraph::content_key
}

std::uint64_t EmbeddingKey(std::uint64_t scene_key, const Eigen::Vector3f& origin,
                           std::uint8_t modality_bits) {
  ContentHash h;
  h.Value(scene_key);
  h.Bytes(origin.data(), sizeof(float) * 3);
  h.Value(modality_bits);
  return h.value();
}

}  // namespace sgalign

// Constructed scenes with known answers for the tests and benchmarks: objects made of
// boxes sampled on their surfaces, a furnished room, and a pair of overlapping sub-scenes cut
// from it and moved by known rigid transforms (the benchmark's protocol, benchmark.md, in
// miniature). Not a substitute for the benchmark generator (sgalign/generator): no occlusion,
// no semantics beyond a label, uniform random surface sampling instead of mesh vertices.
//
// Deterministic for a given seed on every platform (own conversions from a 64-bit engine).
// Thread-safety: values only; a SyntheticRng is used by one thread.
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sgalign/core/scene_graph.h"

namespace sgalign {

class SyntheticRng {
 public:
  explicit SyntheticRng(std::uint64_t seed) : engine_(seed) {}
  double Uniform();                      // [0, 1)
  float Uniform(float lo, float hi);     // [lo, hi)
  float Normal(float sigma);             // N(0, sigma^2), Box-Muller
  int Below(int n);                      // [0, n), n > 0

 private:
  std::mt19937_64 engine_;
};

// round(area * density) points uniformly on the surface of a box of edge lengths `size` centred
// at the origin, then moved by `pose`, each perturbed by isotropic Gaussian noise of `noise_sigma`
// metres.
std::vector<Eigen::Vector3f> SampleBoxSurface(const Eigen::Vector3f& size, const Eigen::Matrix4f& pose,
                                              float density, float noise_sigma, SyntheticRng& rng);

// round(area * density) points uniformly on the parallelogram corner + a u + b v, a, b in [0, 1)
// (floors and walls: only the face a sensor sees), with Gaussian noise as above.
std::vector<Eigen::Vector3f> SamplePlanarPatch(const Eigen::Vector3f& corner, const Eigen::Vector3f& u,
                                               const Eigen::Vector3f& v, float density,
                                               float noise_sigma, SyntheticRng& rng);

// A non-symmetric object of three boxes (an L of two arms of different lengths plus a block on
// one arm), about 1.2 m x 0.8 m x 0.9 m, in its own frame around the origin.
std::vector<Eigen::Vector3f> SampleLShapedObject(float density, float noise_sigma, SyntheticRng& rng);

// A rotation by a random angle in [0, 2 pi) about a random axis, and a random translation with
// each coordinate in [-max_translation, max_translation).
Eigen::Matrix4f RandomRigidTransform(SyntheticRng& rng, float max_translation);
// A random yaw in [0, 2 pi) about z, plus a translation as above (the benchmark's "moved" setting).
Eigen::Matrix4f RandomYawTransform(SyntheticRng& rng, float max_translation);

struct SyntheticRoomConfig {
  float width = 8.F;          // x extent, metres
  float depth = 6.F;          // y extent
  float height = 2.6F;
  int furniture = 40;         // objects besides floor and walls
  int identical_chairs = 4;   // copies of one chair (the paper's main failure case)
  float density = 250.F;      // points per square metre of surface
  float noise_sigma = 0.005F;
  std::uint64_t seed = 1;           // the room's layout, shapes and sizes
  std::uint64_t sampling_seed = 0;  // the surface samples; 0 derives it from `seed`
};

// Object ids from 1; floor, 8 wall segments, then furniture. scan_cloud holds every point with its
// object id.
SceneGraph MakeSyntheticRoom(const SyntheticRoomConfig& config);

struct SyntheticPairConfig {
  // The source keeps the points with x < source_max_x * width, the reference those with
  // x >= reference_min_x * width (fractions of the room's width).
  float source_max_x = 0.6F;
  float reference_min_x = 0.35F;
  int min_object_points = 50;  // objects with fewer points in a sub-scene are dropped (method.md 2)
  float max_translation = 3.F; // of each sub-scene's random yaw + translation
  std::uint64_t seed = 2;
};

struct SyntheticPair {
  SceneGraph source;     // in its own (moved) frame
  SceneGraph reference;  // in its own (moved) frame
  Eigen::Matrix4f gt = Eigen::Matrix4f::Identity();  // maps source frame into reference frame
  std::vector<std::pair<std::int32_t, std::int32_t>> anchors;  // objects present in both
  PointCloud source_cloud;     // every object point of the source, its frame
  PointCloud reference_cloud;  // every object point of the reference, its frame
  // Source points also present in the reference (the ground-truth correspondences' p*), in
  // objects both sub-scenes keep.
  std::vector<Eigen::Vector3f> overlap_source_points;
};

SyntheticPair MakeSyntheticPair(const SceneGraph& room, float room_width,
                                const SyntheticPairConfig& config);
// The source cut from `source_room`, the reference from `reference_room`: the same room (same
// seed) sampled twice (different sampling_seed), so the two sub-scenes share no point, as two
// separate scans of one place. overlap_source_points are then the source points in the overlap
// region.
SyntheticPair MakeSyntheticPair(const SceneGraph& source_room, const SceneGraph& reference_room,
                                float room_width, const SyntheticPairConfig& config);

}  // namespace sgalign

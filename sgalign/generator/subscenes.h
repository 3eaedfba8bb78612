// Sub-scenes and pairs, as the paper's benchmark builds them (benchmark.md "Sub-scenes and
// pairs"): consecutive frames of a scan's trajectory are grouped until the union of their
// visible points reaches a random 20-50% of the scan's points; each group is a sub-scene (at most
// 7 per scan are kept). A pair is two sub-scenes of one scan whose overlap (the fraction of the
// source's points that are also in the reference) is in [0.1, 0.9]; its anchors are the objects
// present in both (at least 50 points in each, method.md section 2).
//
// Thread-safety: pure functions of their inputs and the Rng (SubsceneCutter holds scratch).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sgalign/core/scene_graph.h"
#include "sgalign/generator/camera.h"
#include "sgalign/generator/random.h"

namespace sgalign::generator {

struct SubsceneParams {
  double min_fraction = 0.20;   // of the scan's points, drawn per sub-scene
  double max_fraction = 0.50;
  int max_per_scan = 7;
  int max_candidates = 8;       // groups cut before choosing (the walk is not cut further)
  int min_object_points = 50;   // an object is present with at least this many points
  int min_objects = 2;          // a sub-scene needs this many present objects
  int min_listed_points = 1;    // objects with fewer visible points are not listed at all
  double min_overlap = 0.1;
  double max_overlap = 0.9;
  // Partial views: per object seen by a sub-scene, the probability that the sub-scene sees only
  // the part of its surface on one side of a random plane, as a walk that passes an object from
  // one side. The kept share is log-uniform in [keep_min, keep_max]: glimpses of a few per cent
  // are as likely as halves, which gives the heavy low tail of real pairs. Calibrated so that a
  // shared object's point counts in two sub-scenes differ as in real pairs (min/max: median 0.34,
  // 25th percentile 0.07).
  double partial_object_probability = 0.6;
  double partial_keep_min = 0.02;
  double partial_keep_max = 0.9;
};

// One group of consecutive frames and the scan points it saw (sorted indices).
struct SubsceneCut {
  int index = 0;        // k of the sub-scene id "<scan_id>_<k>"
  int first_frame = 0;
  int last_frame = 0;
  std::vector<std::uint32_t> points;
};

std::vector<SubsceneCut> CutSubscenes(const std::vector<Eigen::Vector3f>& scan_points,
                                      const std::vector<Eigen::Isometry3f>& trajectory,
                                      const PinholeCamera& camera, const DepthTestParams& depth,
                                      const SubsceneParams& params, Rng& rng);

// Applies partial_object_probability to a cut: for each object chosen (point_object[i] is the
// object id of scan point i; points with id 0 are never cut: the caller maps unannotated points
// and structure to 0), drops the cut's points of that object beyond a random plane so that a
// log-uniform keep_min..keep_max share of them stays. cut.points stays sorted. No draw when the
// probability is 0.
void MakeObjectsPartial(SubsceneCut& cut, const std::vector<Eigen::Vector3f>& scan_points,
                        const std::vector<std::int32_t>& point_object, const SubsceneParams& params,
                        Rng& rng);

// The scene graph of a sub-scene from its points (a capture, capture.h: object id per point, 0
// for unannotated points): the scan's objects with their captured points (objects with fewer
// than min_listed_points are left out), the relationships whose two ends are present
// (min_object_points each, as the reference implementation keeps them), and the points as the
// sub-scene's cloud. Same frame as the scan.
SceneGraph SubsceneGraph(const SceneGraph& scan, ScanCloud visible, const std::string& id,
                         const SubsceneParams& params);

// Ids of objects with at least min_points points, sorted.
std::vector<std::int32_t> PresentObjects(const SceneGraph& graph, int min_points);

struct SubscenePairInfo {
  std::size_t src = 0;  // indices into the sub-scene list
  std::size_t ref = 0;
  double overlap = 0;
  std::vector<std::int32_t> anchor_ids;
};

// |src ∩ ref| / |src| over scan point indices.
double Overlap(const std::vector<std::uint32_t>& src, const std::vector<std::uint32_t>& ref);

// Pairs (i < j, src = i) with overlap in [min_overlap, max_overlap] and at least one anchor.
std::vector<SubscenePairInfo> FindPairs(const std::vector<SubsceneCut>& cuts,
                                        const std::vector<SceneGraph>& graphs,
                                        const SubsceneParams& params);

// A random rigid transform for the "moved" setting: rotation about gravity by any angle,
// translation up to max_translation in x and y (and a little in z), and with probability
// tilt_probability a tilt of up to max_tilt radians about a random horizontal axis.
struct MoveParams {
  float max_translation = 3.0F;
  float max_vertical = 0.3F;
  double tilt_probability = 0.5;
  float max_tilt = 0.05F;  // about 3 degrees
};
Eigen::Matrix4f RandomRigidTransform(const MoveParams& params, Rng& rng);

}  // namespace sgalign::generator

// A sub-scene as an independent capture (benchmark.md "Sub-scenes and pairs"): the surfaces that
// a group of frames saw, sampled afresh, then drawn with replacement as the released sub-scans
// are. Two overlapping sub-scenes therefore share no point exactly, and a point of one lies a few
// centimetres from the other's nearest point, as in real 3RScan pairs.
//
// Which surface a capture saw is decided on the scan's vertices (the mesh, SubsceneCut::points,
// after the depth test and the partial views of MakeObjectsPartial): a fresh surface sample is
// seen when its nearest scan vertex is. Overlap and anchors stay defined on that surface, never
// on the stored points.
//
// Thread-safety: pure functions of their inputs and the Rng.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "sgalign/core/point_kdtree.h"
#include "sgalign/core/scene_graph.h"
#include "sgalign/generator/random.h"
#include "sgalign/generator/room_layout.h"
#include "sgalign/generator/scan_sampling.h"
#include "sgalign/generator/subscenes.h"

namespace sgalign::generator {

struct CaptureParams {
  // Distinct surface samples of a capture per scan vertex (the capture's own tessellation is
  // this much sparser than the mesh), and stored points per distinct sample: every stored point
  // is a draw with replacement, so a share 1 - (1 - e^-d) / d of them repeat another exactly
  // (d = draws_per_sample; 2.0 gives 0.57, real sub-scans 0.56-0.59).
  float density_scale = 1.1F;
  double draws_per_sample = 2.0;
  // How densely a capture sees each object varies with how close and how long its frames looked:
  // per object and capture, the density is multiplied by exp(sigma * N(0, 1)) (median 1). With
  // the partial views of SubsceneParams this gives a shared object's point counts in two
  // sub-scenes the spread of real pairs.
  double object_density_log_sigma = 0.45;
};

struct Capture {
  ScanCloud cloud;                         // scan frame; object id 0: unannotated
  std::vector<std::uint32_t> scan_vertex;  // per point: the scan vertex it was seen through
};

// The capture of `cut` in a scan sampled by SampleScan(room, scan_from_room, sampling):
// scan_cloud is that scan's cloud and scan_tree a kd-tree over its points. Points come out in
// the order of their scan vertex (spatially coherent, like a mesh's vertices).
Capture CaptureSubscene(const Room& room, const Eigen::Isometry3f& scan_from_room,
                        const ScanSamplingParams& sampling, const ScanCloud& scan_cloud,
                        const PointKdTree& scan_tree, const SubsceneCut& cut,
                        const CaptureParams& params, Rng& rng);

}  // namespace sgalign::generator

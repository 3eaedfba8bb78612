// The pose search's settings (pose_search.h), apart so that the pipeline's configuration
// (pipeline.h) can hold them without the search's dependencies. Every field is chosen on the
// validation split by `sgalign tune` (docs/tune/); ValidatePoseSearchConfig names the ranges.
#pragma once

namespace sgalign {

struct PoseSearchConfig {
  // Pose hypotheses from the object centres: the verified centre fit and up to hypotheses - 1
  // alternatives (the fit again without the candidates the poses before it explain). 1..8.
  int hypotheses = 2;
  // Object-level ICP's correspondence distances, metres: coarse_distance, their geometric mean,
  // fine_distance. The score's tau is 2 * fine_distance. 0 < fine <= coarse <= 2.
  float coarse_distance = 0.4F;
  float fine_distance = 0.06F;
  // Samples of each source object (of its farthest-point samples) that ICP and the score use.
  // 4..1024.
  int points_per_object = 64;
  // The finest ICP stage may take out a tilt of gravity between the scans up to this (radians);
  // 0 = about gravity only. 0..0.5.
  float max_tilt = 0.1F;
  // Each centre-fit pose is also tried turned about gravity at the other steps of a full turn in
  // this many steps (an indoor room's shell fits itself turned by 90 or 180 degrees, and where
  // walls and floor outweigh the furniture the centre fit takes such a pose), with the
  // translation most candidate centres vote for. ICP at the coarse distance converges from about
  // 5 degrees off. 1..72; 1 = no turned starts.
  int yaw_steps = 36;
  // The screening of the starts judges each on every screening_stride-th of the search's source
  // samples (points_per_object / screening_stride of them): it only ranks the starts, and the
  // `hypotheses` best are then judged on all samples. 1..16.
  int screening_stride = 4;
};

}  // namespace sgalign

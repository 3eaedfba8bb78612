// The pose search's settings (pose_search.h), apart so that the pipeline's configuration
// (pipeline.h) can hold them without the search's dependencies. Every field is chosen on the
// validation split by `sgalign tune` (docs/tune/); ValidatePoseSearchConfig names the ranges.
#pragma once

namespace sgalign {

struct PoseSearchConfig {
  // Pose hypotheses from the object centres: the verified centre fit and up to hypotheses - 1
  // alternatives (the fit again without the candidates the poses before it explain). 1..8.
  int hypotheses = 2;
  // Assignment-pose alternations per hypothesis at most (ICP on the consistent pairs, then the
  // assignment again under the new pose), stopping early when the pairs stop changing. 1..20.
  int rounds = 5;
  // Object-level ICP's correspondence distances, metres: coarse_distance, their geometric mean,
  // fine_distance. The score's tau is 2 * fine_distance. 0 < fine <= coarse <= 2.
  float coarse_distance = 0.4F;
  float fine_distance = 0.06F;
  // Samples of each source object (of its farthest-point samples) that ICP and the score use.
  // 4..1024.
  int points_per_object = 64;
  // Weight of the frame-aware model's cosine in the similarity under a pose, 0..1 (the rest is
  // the first pass's); 1 = the frame-aware model alone. Without a frame-aware model the first
  // pass's similarities are used as they are.
  float frame_weight = 1.F;
  // The finest ICP stage may take out a tilt of gravity between the scans up to this (radians);
  // 0 = about gravity only. 0..0.5.
  float max_tilt = 0.1F;
};

}  // namespace sgalign

// The shared-frame refinement's settings (frame_refinement.h), apart so that the pipeline's
// configuration (pipeline.h) can hold them without the refinement's dependencies.
#pragma once

#include <vector>

namespace sgalign {

struct FrameRefinementConfig {
  // Weight of the frame-aware model's cosine in the refined similarity, 0..1 (the rest is the
  // invariant model's); 1 = the frame-aware model alone.
  float frame_weight = 1.F;
  // Before the second pass the first pass's transform is polished on the samples of its
  // consistent assigned pairs (PolishedTransform): the frame-aware model sees absolute
  // positions, and the centre fit is often off by degrees (partial objects move their centres)
  // or, where a few large objects fit several poses, by 90-180 degrees. ICP about gravity runs
  // from the first pass's transform through `icp_distances` (metres, coarse to fine; empty = no
  // polishing), `icp_iterations` each, on `points_per_object` samples per matched object, each
  // paired with its counterpart only. When the result lays fewer than `accept_fitting_share` of
  // the matched objects onto their counterparts, a grid of `yaw_steps` yaws over the full turn
  // is scored on `search_points_per_object` samples per object and ICP runs from the
  // `icp_starts` best as well; the result with the highest sum of per-object inlier shares
  // (samples within twice the finest distance of the counterpart) wins, and an object fits when
  // at least half its samples are inliers. Measured choices:
  // docs/geometry.md, "Shared-frame refinement".
  std::vector<float> icp_distances = {0.4F, 0.15F, 0.06F};
  int icp_iterations = 10;
  int points_per_object = 32;
  float accept_fitting_share = 0.8F;
  int yaw_steps = 36;
  int search_points_per_object = 16;
  int icp_starts = 2;
  // Two scans need not agree on gravity to the degree (IMU drift, a tilted mount): each ICP
  // result is polished once more with any rotation through all but the coarsest distance. The
  // tilted result is kept when its tilt (the angle between the moved and the reference gravity)
  // is at most `max_tilt` radians and stands out of the fit's noise: its squared Mahalanobis
  // length under the point-to-plane fit's covariance at least `min_tilt_significance` (the
  // residuals of neighbouring samples are correlated, so this is no chi-square quantile; it
  // grows with points_per_object). Otherwise the result about gravity stands: with few matched
  // objects, or none that pins "up", a free tilt fits noise. max_tilt 0 = about gravity only.
  float max_tilt = 0.1F;
  float min_tilt_significance = 30.F;
  // Rounds: the refined matching's consistent pairs (more, and more of them right, than the
  // first pass's) are polished on again, the scenes embedded again under the new transform and
  // the matches verified again, until the consistent pairs stop changing, at most `rounds`
  // times in all.
  int rounds = 5;
  // Other poses: the fit on the first pass's candidates runs again without every candidate
  // consistent with the poses tried so far, up to `alternatives` times; a pose whose support
  // (consistent source objects) is at least `alternative_support` times the first pass's is
  // refined as well, and the refined result whose consistent assigned pairs have the larger sum
  // of invariant similarities is kept (the frame-aware model matches by place, so its pairs
  // agree with any pose; the invariant model says whether they are the same objects).
  int alternatives = 1;
  float alternative_support = 0.5F;
  // Turned poses: a room's shell (floor, walls, ceiling) lies on itself turned by 90 or 180
  // degrees, and where it outweighs the furniture the polish may settle on such a turn. The
  // kept result is turned about gravity by each multiple of 360 / (turns + 1) degrees about its
  // matched reference centres' mean; a turned pose under which the invariant model's own
  // assignment (the first pass's similarities, consistency under that pose) finds at least
  // `turn_support` times the invariant similarity (Agreement) it finds under the kept pose is
  // refined too, and kept when that agreement under its refined transform is larger. Off by
  // default (0): on the benchmark it helps some sets and costs others (docs/geometry.md).
  int turns = 0;
  float turn_support = 0.7F;
  // The input frame: scans that already share a frame (one device's map, rescans registered to
  // their reference as 3RScan ships them) need no pose from the graph, and the polish only
  // moves such a pose off by noise. The invariant model's own assignment is run under the
  // identity (consistency judged in the frames the scans came in); where it finds enough
  // consistent pairs (verification.fit.min_consistent) and lays them onto each other at least
  // as well as under the first pass's polished pose, the refinement runs once in the input
  // frame as given and the pose search is skipped; otherwise, once a result is kept, the input
  // frame is taken where it does at least `input_frame_support` times as well as the kept pose
  // (a prior's margin: a turned room keeps part of the right pose's agreement). "As well" is
  // measured on the points: per pair, the invariant similarity times the share of the source
  // object's samples within twice the finest ICP distance of its counterpart, summed. The
  // centre test cannot judge it, as it grows with the objects' size: under a wrong pose many
  // pairs stay consistent. Measured: docs/geometry.md, "Shared-frame refinement" (step 6, "The
  // input frame's support").
  bool input_frame = true;
  float input_frame_support = 0.6F;
  // Below that support the input frame still wins where the frame-aware model's similarities
  // of its consistent assigned pairs, summed, exceed the kept pose's (Agreement on them). The
  // frame-aware model sees the points as they lie: under a turned room a wall or a bed faces
  // another way than its counterpart, so the cosines drop, while the invariant model's pairs
  // and their point agreement may favour the turned shell. Costs one more embedding of both
  // scenes where the input frame falls below the support. Measured: docs/geometry.md,
  // "Shared-frame refinement" ("The input frame judged by the world-frame model").
  bool input_frame_similarity_judge = true;
  // The refined ranking's consistency bonus from the points: under the polished transform (or
  // the input frame) a consistent candidate's agreement is the share of the source object's
  // `points_per_object` samples within twice the finest ICP distance of the candidate's points,
  // not 1 - (centre residual / threshold)^2. The centre test grows with the objects' size, so
  // a look-alike a metre away still earns part of the bonus; its points do not lie on the
  // source's. The consistency itself (which pairs the assignment may take) stays the centre
  // test's. Measured: docs/geometry.md, "Shared-frame refinement" ("The ranking's bonus from
  // the points").
  bool point_ranking = true;
};

}  // namespace sgalign

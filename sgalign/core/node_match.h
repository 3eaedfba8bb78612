// A source object's candidate counterparts in the reference scene: what node matching produces
// (sgalign/matching/node_matching.h), what a registration reports it used
// (sgalign/geometry/registration_result.h) and what an alignment returns (pipeline.h). Here in
// core because matching and geometry both carry it and neither may include the other's results
// upward. Values only.
#pragma once

#include <cstdint>
#include <vector>

namespace sgalign {

// One candidate reference object for a source object, with its cosine similarity.
struct MatchCandidate {
  std::int32_t ref_id = 0;
  float score = 0.F;
  // Geometric verification succeeded and the two objects' centres agree with its coarse
  // transform (AlignResult::coarse_transform) within AlignOptions::consistency_threshold.
  bool consistent = false;
};

// A source object and its top-K candidates in the reference scene, best first.
struct NodeMatch {
  std::int32_t src_id = 0;
  std::vector<MatchCandidate> candidates;
  // True when, among all candidates of the union of both graphs (method.md section 5), the
  // best one is in the source graph itself (a self-match, counted by IGAR).
  bool best_is_in_own_graph = false;
};

}  // namespace sgalign

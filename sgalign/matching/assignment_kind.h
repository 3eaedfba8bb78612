// Which assignment (assignment.h) turns node matches into object pairs. Its own header so that
// the API options (pipeline.h) can name it without the assignment's Eigen interface.
#pragma once

namespace sgalign {

// How node matches become object pairs (method.md section 6).
enum class AssignmentKind {
  kTopK,           // the paper: independent top-K per source node (not one-to-one)
  kMutualNearest,  // pairs that are each other's best candidate
  kHungarian,      // maximum-weight one-to-one partial assignment with a dustbin
};

}  // namespace sgalign

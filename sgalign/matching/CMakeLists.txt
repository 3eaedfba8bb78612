sgalign_library(sgalign_matching
  SOURCES node_matching.cpp assignment.cpp pair_screening.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen)

# Verification needs the geometry library (coarse_alignment.h); kept apart so that plain node
# matching stays free of it.
sgalign_library(sgalign_match_verification
  SOURCES match_verification.cpp
  PUBLIC_DEPS sgalign_matching sgalign_geometry sgalign_core Eigen3::Eigen)

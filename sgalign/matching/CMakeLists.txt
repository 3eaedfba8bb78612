sgalign_library(sgalign_matching
  SOURCES node_matching.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen)

sgalign_library(sgalign_core
  SOURCES status.cpp scene_graph.cpp predicates.cpp validation.cpp
  PUBLIC_DEPS Eigen3::Eigen fmt::fmt)

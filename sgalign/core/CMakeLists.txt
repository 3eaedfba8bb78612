# The scene graph, its validation, Status, the predicate list, and the kd-tree over 3-D points
# that the geometry, the generator and the benchmark statistics share.
find_package(nanoflann REQUIRED)

sgalign_library(sgalign_core
  SOURCES status.cpp scene_graph.cpp predicates.cpp validation.cpp point_kdtree.cpp
  PUBLIC_DEPS Eigen3::Eigen fmt::fmt
  PRIVATE_DEPS nanoflann::nanoflann)

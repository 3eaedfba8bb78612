# The scene graph, its validation, Status, the predicate list, and the kd-tree over 3-D points
# that the geometry, the generator and the benchmark statistics share.
find_package(nanoflann REQUIRED)

# The small trees' scan (point_scan.h): AVX-512, no contraction into FMA, so that its squared
# distances equal the tree's to the bit.
set_source_files_properties(point_scan_avx512.cpp PROPERTIES COMPILE_OPTIONS
                            "-mavx512f;-mfma;-ffp-contract=off")

sgalign_library(sgalign_core
  SOURCES status.cpp scene_graph.cpp predicates.cpp validation.cpp point_kdtree.cpp point_scan.cpp
          point_scan_avx512.cpp
  PUBLIC_DEPS Eigen3::Eigen fmt::fmt
  PRIVATE_DEPS nanoflann::nanoflann)

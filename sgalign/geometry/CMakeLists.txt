# Geometry: registration and mosaicking from object matches (method.md sections 5 and 6).
# PCL stays inside a few .cpp files of sgalign_geometry (fpfh_features.cpp, pcl_ransac.cpp);
# every header exposes Eigen and std types only, so including them costs nothing extra.
find_package(PCL 1.13 REQUIRED COMPONENTS common io features registration kdtree search filters
             sample_consensus)
find_package(nanoflann REQUIRED)
find_package(Ceres 2.1 REQUIRED)

# Rigid transforms, voxel grid: no PCL.
sgalign_library(sgalign_geometry_base
  SOURCES rigid_transform.cpp voxel_downsample.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen)

# The global mosaic's pose graph (pose_graph.h): the only user of Ceres, kept private here.
sgalign_library(sgalign_pose_graph
  SOURCES pose_graph.cpp
  PUBLIC_DEPS sgalign_core Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)

# The paper's registration and reconstruction metrics: no PCL, for the evaluation report.
sgalign_library(sgalign_eval_geometry
  SOURCES metrics/registration_metrics.cpp metrics/reconstruction_metrics.cpp
  PUBLIC_DEPS sgalign_geometry_base)

sgalign_library(sgalign_geometry
  SOURCES ransac.cpp pcl_ransac.cpp fpfh_features.cpp feature_matching.cpp icp.cpp
          registration.cpp coarse_alignment.cpp mosaic.cpp object_icp.cpp
  PUBLIC_DEPS sgalign_geometry_base sgalign_pose_graph sgalign_core
  PRIVATE_DEPS nanoflann::nanoflann pcl_common pcl_features pcl_search pcl_kdtree
               pcl_sample_consensus pcl_registration)

# gcc 12 reports a false -Warray-bounds inside Eigen::umeyama at -O2 (docs/build-notes); PCL
# translation units include it too.
set_source_files_properties(rigid_transform.cpp ransac.cpp pcl_ransac.cpp fpfh_features.cpp
  PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
# The verification's scoring and pre-test loops over contiguous floats are vectorised: -O3, and
# no assumptions about floating-point exception flags or errno (which nothing reads), so that
# selects and square roots need no branches. Per element, no reassociation and no fused
# multiply-adds (GCC forms them by default, also in ISO mode): every clone, AVX-512 or not,
# gives the results of scalar code.
set_source_files_properties(coarse_alignment.cpp PROPERTIES COMPILE_OPTIONS
  "-O3;-fno-trapping-math;-fno-math-errno;-ffp-contract=off")

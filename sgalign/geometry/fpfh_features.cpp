// Normals and FPFH with PCL (local_features.h). The only PCL feature code of the project: keep
// PCL headers here, out of every header.
#include <cmath>

#include <pcl/features/fpfh.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include "sgalign/geometry/local_features.h"
#include "sgalign/core/point_kdtree.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/voxel_downsample.h"

namespace sgalign {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Normals = pcl::PointCloud<pcl::Normal>;

Cloud::Ptr ToPcl(std::span<const Eigen::Vector3f> points) {
  Cloud::Ptr cloud(new Cloud);
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  cloud->is_dense = true;
  return cloud;
}

// Keeps the points with at least `min_neighbours` others within `radius` (isolated points get
// no stable normal and no meaningful descriptor).
std::vector<Eigen::Vector3f> DropIsolated(std::vector<Eigen::Vector3f> points, float radius,
                                          int min_neighbours) {
  if (min_neighbours <= 0 || points.empty()) return points;
  const PointKdTree tree(points);
  std::vector<Neighbour> nn;
  std::vector<Eigen::Vector3f> kept;
  kept.reserve(points.size());
  for (const auto& p : points) {
    tree.WithinRadius(p, radius, nn);
    // The point itself is among its neighbours.
    if (static_cast<int>(nn.size()) - 1 >= min_neighbours) kept.push_back(p);
  }
  return kept;
}

}  // namespace

LocalFeatures ComputeFpfhFeatures(std::span<const Eigen::Vector3f> points,
                                  const FeatureConfig& config) {
  LocalFeatures out;
  std::vector<Eigen::Vector3f> keypoints = DropIsolated(
      VoxelDownsample(points, config.voxel_size), config.normal_radius, config.min_neighbours);
  if (keypoints.size() < 3) return out;

  const Cloud::Ptr cloud = ToPcl(keypoints);
  pcl::search::KdTree<pcl::PointXYZ>::Ptr search(new pcl::search::KdTree<pcl::PointXYZ>);
  search->setInputCloud(cloud);

  Normals::Ptr normals(new Normals);
  if (config.threads > 1) {
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(static_cast<unsigned>(config.threads));
    ne.setInputCloud(cloud);
    ne.setSearchMethod(search);
    ne.setRadiusSearch(config.normal_radius);
    ne.compute(*normals);
  } else {
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(cloud);
    ne.setSearchMethod(search);
    ne.setRadiusSearch(config.normal_radius);
    ne.compute(*normals);
  }

  // Orient away from the cloud's centroid (frame-independent; see the header), and drop points
  // whose normal could not be estimated, so no NaN reaches the descriptors.
  const Eigen::Vector3f centre = Centroid(keypoints);
  Cloud::Ptr valid(new Cloud);
  Normals::Ptr valid_normals(new Normals);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    Eigen::Vector3f n((*normals)[i].normal_x, (*normals)[i].normal_y, (*normals)[i].normal_z);
    if (!n.allFinite() || n.squaredNorm() < 0.5F) continue;
    if (n.dot(keypoints[i] - centre) < 0.F) n = -n;
    valid->push_back((*cloud)[i]);
    pcl::Normal pn;
    pn.normal_x = n.x();
    pn.normal_y = n.y();
    pn.normal_z = n.z();
    pn.curvature = (*normals)[i].curvature;
    valid_normals->push_back(pn);
  }
  valid->is_dense = true;
  if (valid->size() < 3) return out;

  pcl::search::KdTree<pcl::PointXYZ>::Ptr valid_search(new pcl::search::KdTree<pcl::PointXYZ>);
  valid_search->setInputCloud(valid);
  pcl::PointCloud<pcl::FPFHSignature33> fpfh;
  if (config.threads > 1) {
    pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fe(
        static_cast<unsigned>(config.threads));
    fe.setInputCloud(valid);
    fe.setInputNormals(valid_normals);
    fe.setSearchMethod(valid_search);
    fe.setRadiusSearch(config.feature_radius);
    fe.compute(fpfh);
  } else {
    pcl::FPFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fe;
    fe.setInputCloud(valid);
    fe.setInputNormals(valid_normals);
    fe.setSearchMethod(valid_search);
    fe.setRadiusSearch(config.feature_radius);
    fe.compute(fpfh);
  }

  out.points.reserve(valid->size());
  out.normals.reserve(valid->size());
  out.descriptors.resize(static_cast<Eigen::Index>(valid->size()), kFpfhBins);
  Eigen::Index row = 0;
  for (std::size_t i = 0; i < valid->size(); ++i) {
    const Eigen::Map<const Eigen::Matrix<float, 1, kFpfhBins>> h(fpfh[i].histogram);
    if (!h.allFinite()) continue;
    out.points.emplace_back((*valid)[i].x, (*valid)[i].y, (*valid)[i].z);
    out.normals.emplace_back((*valid_normals)[i].normal_x, (*valid_normals)[i].normal_y,
                             (*valid_normals)[i].normal_z);
    out.descriptors.row(row++) = h;
  }
  out.descriptors.conservativeResize(row, kFpfhBins);
  return out;
}

}  // namespace sgalign

// The point filters of the HDA (hda/hda.h, step 2): PCL stays in this file.

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hda/hda.h"

namespace trnsim {

std::vector<Eigen::Vector3f> FilterPoints(const std::vector<Eigen::Vector3f>& points_L,
                                          const HdaConfig& config) {
  if (points_L.empty()) return {};
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->points.reserve(points_L.size());
  Eigen::Vector3f lo = points_L.front(), hi = points_L.front();
  for (const Eigen::Vector3f& p : points_L) {
    cloud->points.emplace_back(p.x(), p.y(), p.z());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  cloud->width = static_cast<uint32_t>(cloud->points.size());
  cloud->height = 1;
  cloud->is_dense = true;

  if (config.voxel_leaf_m > 0.0) {
    // PCL indexes voxels with a 32-bit integer: the vertical leaf grows until
    // the box fits (heights vary little within a voxel column of a map cell).
    const double leaf = config.voxel_leaf_m;
    const double nx = std::floor((hi.x() - lo.x()) / leaf) + 1.0;
    const double ny = std::floor((hi.y() - lo.y()) / leaf) + 1.0;
    double leaf_z = leaf;
    while ((std::floor((hi.z() - lo.z()) / leaf_z) + 1.0) * nx * ny >
           0.5 * static_cast<double>(std::numeric_limits<int32_t>::max())) {
      leaf_z *= 2.0;
    }
    pcl::VoxelGrid<pcl::PointXYZ> voxel;
    voxel.setInputCloud(cloud);
    voxel.setLeafSize(static_cast<float>(leaf), static_cast<float>(leaf),
                      static_cast<float>(leaf_z));
    auto thinned = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    voxel.filter(*thinned);
    cloud = thinned;
  }
  if (config.outlier_neighbours > 0 &&
      cloud->size() > static_cast<size_t>(config.outlier_neighbours) + 1) {
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
    sor.setInputCloud(cloud);
    sor.setMeanK(config.outlier_neighbours);
    sor.setStddevMulThresh(config.outlier_stddev);
    auto kept = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    sor.filter(*kept);
    cloud = kept;
  }
  std::vector<Eigen::Vector3f> out;
  out.reserve(cloud->size());
  for (const pcl::PointXYZ& p : cloud->points) out.emplace_back(p.x, p.y, p.z);
  return out;
}

}  // namespace trnsim

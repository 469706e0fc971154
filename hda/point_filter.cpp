// The point filters of the HDA (hda/hda.h, step 2): PCL stays in this file.

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "hda/hda.h"

namespace trnsim {
namespace {

// Statistical outlier removal with PCL's rule (mean distance to the k nearest
// neighbours against the mean + stddev_mul standard deviations of that
// statistic over the cloud) and a bucket grid in East/North for the
// neighbour search: the clouds are 2.5-D, so a column of buckets holds few
// points. Neighbours are searched in the 3 x 3 buckets around a point's own
// (5 x 5 when those hold fewer than k others).
std::vector<Eigen::Vector3f> RemoveOutliersGrid(const std::vector<Eigen::Vector3f>& pts, int k,
                                                double stddev_mul) {
  const size_t n = pts.size();
  Eigen::Vector2f lo = pts.front().head<2>(), hi = lo;
  for (const Eigen::Vector3f& p : pts) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const double area = std::max(1e-6, double(hi.x() - lo.x()) * double(hi.y() - lo.y()));
  // About k / 4 points per bucket: the 3 x 3 around a point hold about 2k.
  const double b = std::max(1e-3, std::sqrt(0.25 * area * k / static_cast<double>(n)));
  const int nx = static_cast<int>((hi.x() - lo.x()) / b) + 1;
  const int ny = static_cast<int>((hi.y() - lo.y()) / b) + 1;
  // The points sorted by bucket (contiguous neighbour scans).
  std::vector<int> start(static_cast<size_t>(nx) * ny + 1, 0);
  std::vector<int> cell(n);
  for (size_t i = 0; i < n; ++i) {
    const int cx = std::min(nx - 1, static_cast<int>((pts[i].x() - lo.x()) / b));
    const int cy = std::min(ny - 1, static_cast<int>((pts[i].y() - lo.y()) / b));
    cell[i] = cy * nx + cx;
    ++start[cell[i] + 1];
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<Eigen::Vector3f> sp(n);
  std::vector<int> scell(n);
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i) {
      const int q = fill[cell[i]]++;
      sp[q] = pts[i];
      scell[q] = cell[i];
    }
  }
  std::vector<float> mean_d(n);
  std::vector<float> best(static_cast<size_t>(k));
  for (size_t i = 0; i < n; ++i) {
    const int cx = scell[i] % nx, cy = scell[i] / nx;
    const Eigen::Vector3f p = sp[i];
    for (int ring = 1; ring <= 2; ++ring) {
      int found = 0;
      std::fill(best.begin(), best.end(), std::numeric_limits<float>::infinity());
      for (int y = std::max(0, cy - ring); y <= std::min(ny - 1, cy + ring); ++y) {
        const int x0 = std::max(0, cx - ring), x1 = std::min(nx - 1, cx + ring);
        // Buckets x0..x1 of row y are contiguous in sp.
        for (int q = start[y * nx + x0]; q < start[y * nx + x1 + 1]; ++q) {
          if (static_cast<size_t>(q) == i) continue;
          const float d2 = (sp[q] - p).squaredNorm();
          ++found;
          if (d2 < best.back()) {
            int m = k - 1;
            while (m > 0 && best[m - 1] > d2) {
              best[m] = best[m - 1];
              --m;
            }
            best[m] = d2;
          }
        }
      }
      if (found >= k || ring == 2) {
        double sum = 0.0;
        int used = 0;
        for (float d2 : best) {
          if (std::isfinite(d2)) {
            sum += std::sqrt(d2);
            ++used;
          }
        }
        mean_d[i] =
            used > 0 ? static_cast<float>(sum / used) : std::numeric_limits<float>::infinity();
        break;
      }
    }
  }
  double sum = 0.0, sum2 = 0.0;
  size_t m = 0;
  for (float d : mean_d) {
    if (!std::isfinite(d)) continue;
    sum += d;
    sum2 += double(d) * d;
    ++m;
  }
  if (m < 2) return pts;
  const double mu = sum / m;
  const double sigma = std::sqrt(std::max(0.0, (sum2 - m * mu * mu) / (m - 1)));
  const double limit = mu + stddev_mul * sigma;
  std::vector<Eigen::Vector3f> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (mean_d[i] <= limit) out.push_back(sp[i]);
  }
  return out;
}

}  // namespace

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
  if (config.outlier_neighbours > 0 && config.outlier_method == OutlierMethod::kGrid &&
      cloud->size() > static_cast<size_t>(config.outlier_neighbours) + 1) {
    std::vector<Eigen::Vector3f> pts;
    pts.reserve(cloud->size());
    for (const pcl::PointXYZ& p : cloud->points) pts.emplace_back(p.x, p.y, p.z);
    return RemoveOutliersGrid(pts, config.outlier_neighbours, config.outlier_stddev);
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

#include "sensors/lidar_gimbal.h"

#include <Eigen/Geometry>

#include "core/errors.h"

namespace trnsim {

GimbalConfig LoadGimbalConfig(const ConfigNode& node) {
  GimbalConfig c;
  std::vector<double> grid;
  node.Read("grid", &grid);
  if (!grid.empty()) {
    if (grid.size() != 2 || grid[0] < 1 || grid[1] < 1 || grid[0] > 100 || grid[1] > 100 ||
        grid[0] != std::floor(grid[0]) || grid[1] != std::floor(grid[1])) {
      node.Fail("grid", "expected [rows, cols], whole numbers in [1, 100]");
    }
    c.rows = static_cast<int>(grid[0]);
    c.cols = static_cast<int>(grid[1]);
  }
  node.Read("spacing_m", &c.spacing_m);
  node.CheckRange("spacing_m", c.spacing_m, 0.0, 10000.0);
  node.Read("aim_en_m", &c.aim_en_m);
  node.Finish();
  return c;
}

Eigen::Vector2d CalcGimbalAim(const GimbalConfig& config, int k) {
  TRNSIM_DEMAND(k >= 0 && config.rows > 0 && config.cols > 0);
  k %= config.points();
  const int r = k / config.cols;
  int c = k % config.cols;
  if (r % 2 == 1) c = config.cols - 1 - c;
  return config.aim_en_m + config.spacing_m * Eigen::Vector2d(c - 0.5 * (config.cols - 1),
                                                              r - 0.5 * (config.rows - 1));
}

Pose CalcAimedX_MS(const Eigen::Vector3d& p_MS_M, const Eigen::Vector3d& aim_M,
                   const LandingFrame& L) {
  const Eigen::Vector3d z = (aim_M - p_MS_M).normalized();
  const Eigen::Vector3d east = L.R_ML().col(0);
  Eigen::Vector3d x = east - east.dot(z) * z;
  TRNSIM_DEMAND(x.norm() > 1e-6);
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return MakePose(R, p_MS_M);
}

}  // namespace trnsim

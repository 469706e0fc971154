#include "sensors/velocimeter.h"

#include <cmath>

#include "env/moon.h"

namespace trnsim {

VelocimeterConfig LoadVelocimeterConfig(const ConfigNode& node) {
  VelocimeterConfig c;
  node.Read("rate_hz", &c.rate_hz);
  node.Read("max_height_m", &c.max_height_m);
  node.Read("max_speed_mps", &c.max_speed_mps);
  node.Read("bias_sigma_mps", &c.bias_sigma_mps);
  node.Read("scale_factor_sigma", &c.scale_factor_sigma);
  node.Read("noise_sigma_mps", &c.noise_sigma_mps);
  node.CheckRange("rate_hz", c.rate_hz, 0.0, 1000.0, /*lo_open=*/true);
  node.CheckPositive("max_height_m", c.max_height_m);
  node.CheckPositive("max_speed_mps", c.max_speed_mps);
  node.CheckRange("bias_sigma_mps", c.bias_sigma_mps, 0.0, 100.0);
  node.CheckRange("scale_factor_sigma", c.scale_factor_sigma, 0.0, 0.5);
  node.CheckRange("noise_sigma_mps", c.noise_sigma_mps, 0.0, 100.0);
  node.Finish();
  return c;
}

Velocimeter::Velocimeter(const VelocimeterConfig& config, Rng rng) : config_(config), rng_(rng) {
  // Drawn once per instance, in this order: bias E, N, U, then scale factor E, N, U.
  for (int i = 0; i < 3; ++i) bias_mps_[i] = rng_.Normal(0.0, config_.bias_sigma_mps);
  for (int i = 0; i < 3; ++i) scale_factor_[i] = rng_.Normal(0.0, config_.scale_factor_sigma);
}

VelocimeterSample Velocimeter::CalcSample(const KinematicState& truth,
                                          const TerrainSource& terrain) {
  VelocimeterSample sample;
  sample.t = truth.t;
  Eigen::Vector3d noise;
  for (int i = 0; i < 3; ++i) noise[i] = rng_.Normal(0.0, config_.noise_sigma_mps);

  const Ellipsoid& ellipsoid = Ellipsoid::Moon();
  const Geodetic g = ellipsoid.CalcGeodetic(truth.p_MB_M);
  const double height_m = terrain.CalcHeightAboveTerrain(truth.p_MB_M);
  const Eigen::Matrix3d R_ML = ellipsoid.CalcRotationEnu(g.lat_rad, g.lon_rad);
  sample.truth_enu_mps = R_ML.transpose() * truth.v_MB_M;

  const double speed = truth.v_MB_M.norm();
  sample.valid = height_m < config_.max_height_m && speed > 0.0 && speed <= config_.max_speed_mps;
  if (sample.valid) {
    sample.measured_enu_mps =
        sample.truth_enu_mps.cwiseProduct(Eigen::Vector3d::Ones() + scale_factor_) + noise +
        bias_mps_;
  }
  return sample;
}

}  // namespace trnsim

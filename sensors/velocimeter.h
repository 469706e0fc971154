#pragma once
// Doppler velocimeter (REFERENCE.md, Table 5 and equation (2)): each of the
// East, North and Up components of the vehicle's velocity relative to the
// surface (v_MB_M, the velocity relative to the Moon-fixed frame), expressed
// in the local-level ENU frame at the vehicle's geodetic (lat, lon):
//
//   v_sensor = v_truth (1 + SF) + v_noise + v_bias      (per component)
//
// SF ~ N(0, scale_factor_sigma) and v_bias ~ N(0, bias_sigma_mps) are drawn
// once per instance and per component; v_noise ~ N(0, noise_sigma_mps) per
// sample and component. Valid when the height above terrain is < max_height_m
// and the speed is in (0, max_speed_mps]; otherwise valid = false and the
// measured values are NaN. Noise is drawn for every sample, valid or not.

#include <Eigen/Core>

#include <limits>

#include "core/config.h"
#include "core/rng.h"
#include "core/sim_time.h"
#include "core/state.h"
#include "env/terrain.h"

namespace trnsim {

struct VelocimeterConfig {  // REFERENCE.md Table 5 / eq. (2)
  double rate_hz = 5.0;
  double max_height_m = 2000.0;
  double max_speed_mps = 200.0;
  double bias_sigma_mps = 0.1;
  double scale_factor_sigma = 0.001;
  double noise_sigma_mps = 0.03;
};

/// Reads the keys above (all optional), validates them and calls Finish().
VelocimeterConfig LoadVelocimeterConfig(const ConfigNode& node);

struct VelocimeterSample {
  SimTime t;
  bool valid = false;
  Eigen::Vector3d truth_enu_mps =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d measured_enu_mps =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

class Velocimeter {
 public:
  /// Draws the per-component bias and scale factor once from `rng`.
  Velocimeter(const VelocimeterConfig& config, Rng rng);

  /// One sample at truth.t; the height gate uses the terrain height below
  /// the vehicle (`terrain`).
  VelocimeterSample CalcSample(const KinematicState& truth, const TerrainSource& terrain);

  const Eigen::Vector3d& bias_mps() const { return bias_mps_; }
  const Eigen::Vector3d& scale_factor() const { return scale_factor_; }
  const VelocimeterConfig& config() const { return config_; }

 private:
  VelocimeterConfig config_;
  Rng rng_;
  Eigen::Vector3d bias_mps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d scale_factor_ = Eigen::Vector3d::Zero();
};

}  // namespace trnsim

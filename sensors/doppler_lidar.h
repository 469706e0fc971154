#pragma once
// Navigation-Doppler-Lidar-style velocimeter: three (or more)
// beams fixed in the sensor frame S, each measuring its slant range and the
// line-of-sight velocity of the sensor relative to the ground, from which the
// velocity vector is solved by least squares.
//
// Line-of-sight velocity of beam i (unit direction u_i in M): the rate at
// which the range closes, v_los_i = u_i . v_MS_M (positive when approaching the
// ground), where v_MS_M = v_MB_M + w_MB_M x (R_MB p_BS_B) is the velocity of
// the sensor point relative to the (Moon-fixed) surface.
//   measured v_los_i = v_los_i + bv_i + N(0, velocity_noise_sigma_mps)
//   measured range_i = range_i + br_i + N(0, range_noise_sigma_m)
// with per-beam biases bv_i ~ N(0, velocity_bias_sigma_mps) and br_i ~ N(0,
// range_bias_sigma_m) drawn once per instance (bv for all beams, then br). Per
// sample and beam, in beam order: one normal for velocity, one for range, one
// uniform for dropout, drawn whatever happens.
// A beam is valid when it hits within [min_range_m, max_range_m], |v_los| <=
// max_speed_mps and it did not drop out. With >= 3 valid beams whose
// directions span 3-D, v_S = argmin sum (u_i,S . v - m_i)^2 = (A^T A)^-1 A^T m
// (A's rows the beam directions in S), its covariance sigma_v^2 (A^T A)^-1, and
// v_M = R_MS v_S; otherwise the velocity is invalid (NaN).
//
// YAML (data/sensors/ndl.yaml): name, rate_hz, min_range_m, max_range_m,
// max_speed_mps, range_noise_sigma_m, range_bias_sigma_m,
// velocity_noise_sigma_mps, velocity_bias_sigma_mps, dropout_probability,
// beams [{azimuth_deg, off_boresight_deg}], mounting {...}.

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/rng.h"
#include "core/sim_time.h"
#include "render/ray_caster.h"
#include "sensors/lidar_common.h"

namespace trnsim {

struct DopplerLidarConfig {
  std::string name = "ndl";
  double rate_hz = 20.0;
  double min_range_m = 0.5;
  double max_range_m = 7000.0;
  double max_speed_mps = 200.0;
  double range_noise_sigma_m = 0.3;
  double range_bias_sigma_m = 0.1;
  double velocity_noise_sigma_mps = 0.01;
  double velocity_bias_sigma_mps = 0.005;
  double dropout_probability = 0.0;
  /// Three beams 22.5 deg off the boresight, 120 deg apart (an NDL-like head).
  std::vector<Eigen::Vector3d> beams_S = DefaultBeams();
  MountingConfig mounting;
  static std::vector<Eigen::Vector3d> DefaultBeams();
};

DopplerLidarConfig LoadDopplerLidarConfig(const ConfigNode& node);
DopplerLidarConfig LoadDopplerLidarConfigFile(const std::filesystem::path& path);

struct DopplerBeamSample {
  bool valid = false;
  double truth_range_m = std::numeric_limits<double>::quiet_NaN();
  double measured_range_m = std::numeric_limits<double>::quiet_NaN();
  double truth_los_mps = std::numeric_limits<double>::quiet_NaN();
  double measured_los_mps = std::numeric_limits<double>::quiet_NaN();
};

struct DopplerLidarSample {
  SimTime t;
  std::vector<DopplerBeamSample> beams;
  bool velocity_valid = false;
  Eigen::Vector3d truth_v_S = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d measured_v_S =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d truth_v_M = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d measured_v_M =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Matrix3d cov_v_S = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

class DopplerLidar {
 public:
  DopplerLidar(const DopplerLidarConfig& config, Rng rng);
  DopplerLidarSample CalcSample(const BodyMotion& motion, const RayCaster& caster);
  const std::vector<double>& velocity_bias_mps() const { return velocity_bias_mps_; }
  const std::vector<double>& range_bias_m() const { return range_bias_m_; }
  const DopplerLidarConfig& config() const { return config_; }

 private:
  DopplerLidarConfig config_;
  Rng rng_;
  std::vector<double> velocity_bias_mps_;
  std::vector<double> range_bias_m_;
};

}  // namespace trnsim

#pragma once
// Multi-beam laser altimeter: N beams, each a thin ray cast on a
// RayCaster, with directions in the sensor frame S from YAML.
//
//   range_i = truth_i + b_i + N(0, sigma_floor^2 + (sigma_fraction truth_i)^2)
//
// The per-beam bias b_i ~ N(0, range_bias_sigma_m) is drawn once per instance;
// per sample and beam one normal and one uniform (dropout) are drawn whatever
// happens. A beam is valid when it hits within [min_range_m, max_range_m] and
// did not drop out; otherwise valid = false and the measured range is NaN.
// The height estimate of a beam is range * cos(angle between the beam and the
// local vertical at the vehicle), and the sample's height is the mean over
// valid beams (NaN when none).
//
// YAML (data/sensors/laser_altimeter.yaml): name, rate_hz, min_range_m,
// max_range_m, range_noise_sigma_m, range_noise_fraction, range_bias_sigma_m,
// dropout_probability, beams [{azimuth_deg, off_boresight_deg}], mounting {...}.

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

struct LaserAltimeterConfig {
  std::string name = "laser_altimeter";
  double rate_hz = 10.0;
  double min_range_m = 1.0;
  double max_range_m = 20000.0;
  double range_noise_sigma_m = 0.1;
  double range_noise_fraction = 1e-4;
  double range_bias_sigma_m = 0.1;
  double dropout_probability = 0.0;
  std::vector<Eigen::Vector3d> beams_S = {Eigen::Vector3d::UnitZ()};
  MountingConfig mounting;
};

LaserAltimeterConfig LoadLaserAltimeterConfig(const ConfigNode& node);
LaserAltimeterConfig LoadLaserAltimeterConfigFile(const std::filesystem::path& path);

struct LaserBeamSample {
  bool valid = false;
  double truth_range_m = std::numeric_limits<double>::quiet_NaN();
  double measured_range_m = std::numeric_limits<double>::quiet_NaN();
  double measured_height_m = std::numeric_limits<double>::quiet_NaN();
};

struct LaserAltimeterSample {
  SimTime t;
  std::vector<LaserBeamSample> beams;
  int valid_beams = 0;
  double measured_height_m = std::numeric_limits<double>::quiet_NaN();  ///< mean over valid beams
};

class LaserAltimeter {
 public:
  LaserAltimeter(const LaserAltimeterConfig& config, Rng rng);
  LaserAltimeterSample CalcSample(const BodyMotion& motion, const RayCaster& caster);
  /// One sample from a pose of S in M.
  LaserAltimeterSample CalcSampleAt(const Pose& X_MS, SimTime t, const RayCaster& caster);
  const std::vector<double>& bias_m() const { return bias_m_; }
  const LaserAltimeterConfig& config() const { return config_; }

 private:
  LaserAltimeterConfig config_;
  Rng rng_;
  std::vector<double> bias_m_;
};

}  // namespace trnsim

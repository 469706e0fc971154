#include "sensors/imu.h"

#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <functional>
#include <sstream>
#include <string_view>

#include "core/errors.h"
#include "core/frames.h"

namespace trnsim {
namespace {

constexpr double kArcsecToRad = kDegToRad / 3600.0;
constexpr double kDegPerHourToRadps = kDegToRad / 3600.0;
constexpr double kDegPerRootHourToRadPerRootS = kDegToRad / 60.0;  // sqrt(3600 s) = 60 sqrt(s)

/// One numeric key of ImuConfig with its allowed range [lo, hi] (lo open when
/// lo_open). The same table drives the loader and the validation.
struct NumericKey {
  std::string_view key;
  double ImuConfig::*field;
  double lo;
  double hi;
  bool lo_open;
};

constexpr std::array<NumericKey, 13> kNumericKeys = {{
    {"rate_hz", &ImuConfig::rate_hz, 0.0, 1.0e4, true},
    {"accel_bias_ug", &ImuConfig::accel_bias_ug, 0.0, 1.0e6, false},
    {"accel_bias_rw_ug_per_rts", &ImuConfig::accel_bias_rw_ug_per_rts, 0.0, 1.0e6, false},
    {"accel_vrw_ug_per_rthz", &ImuConfig::accel_vrw_ug_per_rthz, 0.0, 1.0e6, false},
    {"accel_scale_ppm", &ImuConfig::accel_scale_ppm, 0.0, 1.0e5, false},
    // Small-angle model: at most 1 deg.
    {"accel_misalignment_arcsec", &ImuConfig::accel_misalignment_arcsec, 0.0, 3600.0, false},
    {"accel_dv_lsb_mps", &ImuConfig::accel_dv_lsb_mps, 0.0, 1.0, false},
    {"gyro_bias_deg_per_h", &ImuConfig::gyro_bias_deg_per_h, 0.0, 1.0e6, false},
    {"gyro_bias_rw_deg_per_h_per_rts", &ImuConfig::gyro_bias_rw_deg_per_h_per_rts, 0.0, 1.0e6,
     false},
    {"gyro_arw_deg_per_rth", &ImuConfig::gyro_arw_deg_per_rth, 0.0, 1.0e6, false},
    {"gyro_scale_ppm", &ImuConfig::gyro_scale_ppm, 0.0, 1.0e5, false},
    {"gyro_misalignment_arcsec", &ImuConfig::gyro_misalignment_arcsec, 0.0, 3600.0, false},
    {"gyro_dtheta_lsb_rad", &ImuConfig::gyro_dtheta_lsb_rad, 0.0, 0.1, false},
}};

using FailFn = std::function<void(std::string_view key, const std::string& message)>;

/// Checks every key of `c`; calls `fail` (which throws) for the first bad one.
void CheckImuConfig(const ImuConfig& c, const FailFn& fail) {
  if (c.name.empty()) fail("name", "the IMU name must not be empty");
  for (const NumericKey& k : kNumericKeys) {
    const double v = c.*k.field;
    const bool ok = (k.lo_open ? v > k.lo : v >= k.lo) && v <= k.hi;  // false for NaN
    if (!ok) {
      std::ostringstream ss;
      ss << "value " << v << " is out of range; expected " << (k.lo_open ? "(" : "[") << k.lo
         << ", " << k.hi << "]";
      fail(k.key, ss.str());
    }
  }
}

/// S + M from the per-axis scale factors and the six off-diagonal terms.
Eigen::Matrix3d ErrorMatrix(const Eigen::Vector3d& scale, const Eigen::Matrix3d& misalignment) {
  Eigen::Matrix3d E = misalignment;
  E.diagonal() += scale;
  return E;
}

/// Draws the off-diagonal terms in the order m_01, m_02, m_10, m_12, m_20, m_21.
Eigen::Matrix3d DrawMisalignment(Rng* rng, double sigma_rad) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i != j) M(i, j) = rng->Normal(0.0, sigma_rad);
    }
  }
  return M;
}

Eigen::Vector3d DrawVector(Rng* rng, double sigma) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = rng->Normal(0.0, sigma);
  return v;
}

/// Rounds `x + *residual` to multiples of `lsb` and keeps the remainder in *residual.
Eigen::Vector3d Quantize(const Eigen::Vector3d& x, double lsb, Eigen::Vector3d* residual) {
  const Eigen::Vector3d want = x + *residual;
  const Eigen::Vector3d q = (want / lsb).array().round().matrix() * lsb;
  *residual = want - q;
  return q;
}

}  // namespace

void ImuConfig::Validate() const {
  CheckImuConfig(*this, [](std::string_view key, const std::string& message) {
    throw ConfigError("", 0, std::string(key), message);
  });
}

ImuConfig LoadImuConfig(const ConfigNode& node) {
  ImuConfig c;
  node.Read("name", &c.name);
  for (const NumericKey& k : kNumericKeys) node.Read(k.key, &(c.*k.field));
  CheckImuConfig(
      c, [&node](std::string_view key, const std::string& message) { node.Fail(key, message); });
  node.Finish();
  return c;
}

ImuConfig LoadImuConfigFile(const std::filesystem::path& path) {
  return LoadImuConfig(ConfigNode::LoadFile(path));
}

ImuSigmas ToImuSigmas(const ImuConfig& c) {
  ImuSigmas s;
  s.accel_bias_mps2 = c.accel_bias_ug * kMicroG_mps2;
  s.accel_bias_rw_mps2_per_rts = c.accel_bias_rw_ug_per_rts * kMicroG_mps2;
  s.accel_vrw_mps_per_rts = c.accel_vrw_ug_per_rthz * kMicroG_mps2;
  s.accel_scale = c.accel_scale_ppm * 1e-6;
  s.accel_misalignment_rad = c.accel_misalignment_arcsec * kArcsecToRad;
  s.accel_dv_lsb_mps = c.accel_dv_lsb_mps;
  s.gyro_bias_radps = c.gyro_bias_deg_per_h * kDegPerHourToRadps;
  s.gyro_bias_rw_radps_per_rts = c.gyro_bias_rw_deg_per_h_per_rts * kDegPerHourToRadps;
  s.gyro_arw_rad_per_rts = c.gyro_arw_deg_per_rth * kDegPerRootHourToRadPerRootS;
  s.gyro_scale = c.gyro_scale_ppm * 1e-6;
  s.gyro_misalignment_rad = c.gyro_misalignment_arcsec * kArcsecToRad;
  s.gyro_dtheta_lsb_rad = c.gyro_dtheta_lsb_rad;
  return s;
}

Eigen::Matrix3d ImuErrors::accel_matrix() const {
  return Eigen::Matrix3d::Identity() + ErrorMatrix(accel_scale, accel_misalignment_rad);
}

Eigen::Matrix3d ImuErrors::gyro_matrix() const {
  return Eigen::Matrix3d::Identity() + ErrorMatrix(gyro_scale, gyro_misalignment_rad);
}

Imu::Imu(const ImuConfig& config, Rng rng) : config_(config), rng_(rng) {
  config_.Validate();
  sigmas_ = ToImuSigmas(config_);
  period_ = SimTime::PeriodOfRate(config_.rate_hz);
  // Per-run draws, in the order stated in the header.
  errors_.accel_bias_mps2 = DrawVector(&rng_, sigmas_.accel_bias_mps2);
  errors_.accel_scale = DrawVector(&rng_, sigmas_.accel_scale);
  errors_.accel_misalignment_rad = DrawMisalignment(&rng_, sigmas_.accel_misalignment_rad);
  errors_.gyro_bias_radps = DrawVector(&rng_, sigmas_.gyro_bias_radps);
  errors_.gyro_scale = DrawVector(&rng_, sigmas_.gyro_scale);
  errors_.gyro_misalignment_rad = DrawMisalignment(&rng_, sigmas_.gyro_misalignment_rad);
  accel_error_matrix_ = ErrorMatrix(errors_.accel_scale, errors_.accel_misalignment_rad);
  gyro_error_matrix_ = ErrorMatrix(errors_.gyro_scale, errors_.gyro_misalignment_rad);
}

ImuMeasurement Imu::CalcMeasurement(SimTime t, const Eigen::Vector3d& f_true_B_mps2,
                                    const Eigen::Vector3d& w_true_IB_B_radps) {
  TRNSIM_DEMAND(!has_last_ || t > last_t_);
  const double dt = has_last_ ? (t - last_t_).seconds() : period_.seconds();
  has_last_ = true;
  last_t_ = t;
  const double sqrt_dt = std::sqrt(dt);

  // Per-sample draws, in the order stated in the header.
  const Eigen::Vector3d n_a = DrawVector(&rng_, sigmas_.accel_vrw_mps_per_rts / sqrt_dt);
  errors_.accel_bias_drift_mps2 += DrawVector(&rng_, sigmas_.accel_bias_rw_mps2_per_rts * sqrt_dt);
  const Eigen::Vector3d n_g = DrawVector(&rng_, sigmas_.gyro_arw_rad_per_rts / sqrt_dt);
  errors_.gyro_bias_drift_radps += DrawVector(&rng_, sigmas_.gyro_bias_rw_radps_per_rts * sqrt_dt);

  ImuMeasurement m;
  m.t = t;
  m.dt_s = dt;
  // (I + S + M) x written as x + (S + M) x, so that a zero-error IMU returns
  // the truth bit for bit.
  m.f_B_mps2 = f_true_B_mps2 + accel_error_matrix_ * f_true_B_mps2 +
               (errors_.accel_bias_mps2 + errors_.accel_bias_drift_mps2) + n_a;
  m.w_IB_B_radps = w_true_IB_B_radps + gyro_error_matrix_ * w_true_IB_B_radps +
                   (errors_.gyro_bias_radps + errors_.gyro_bias_drift_radps) + n_g;
  m.dv_B_mps = m.f_B_mps2 * dt;
  m.dtheta_B_rad = m.w_IB_B_radps * dt;

  double accel_var = std::pow(sigmas_.accel_vrw_mps_per_rts / sqrt_dt, 2);
  double gyro_var = std::pow(sigmas_.gyro_arw_rad_per_rts / sqrt_dt, 2);
  if (sigmas_.accel_dv_lsb_mps > 0.0) {
    m.dv_B_mps = Quantize(m.dv_B_mps, sigmas_.accel_dv_lsb_mps, &dv_residual_mps_);
    m.f_B_mps2 = m.dv_B_mps / dt;
    accel_var += std::pow(sigmas_.accel_dv_lsb_mps / dt, 2) / 12.0;
  }
  if (sigmas_.gyro_dtheta_lsb_rad > 0.0) {
    m.dtheta_B_rad = Quantize(m.dtheta_B_rad, sigmas_.gyro_dtheta_lsb_rad, &dtheta_residual_rad_);
    m.w_IB_B_radps = m.dtheta_B_rad / dt;
    gyro_var += std::pow(sigmas_.gyro_dtheta_lsb_rad / dt, 2) / 12.0;
  }
  m.accel_sigma_mps2 = Eigen::Vector3d::Constant(std::sqrt(accel_var));
  m.gyro_sigma_radps = Eigen::Vector3d::Constant(std::sqrt(gyro_var));
  m.valid = true;
  return m;
}

}  // namespace trnsim

#pragma once
// Inertial measurement unit: a three-axis accelerometer measuring the specific
// force of the body B relative to the inertial frame I (f = a_IB - g), in B,
// and a three-axis gyro measuring the angular rate of B relative to I, in B.
// The sensor axes are nominally B's axes and the unit sits at B's origin (no
// lever arm); small mounting and non-orthogonality errors are the
// misalignment matrices below.
//
// Measurement model, per axis triad (Groves, "Principles of GNSS, Inertial,
// and Multisensor Integrated Navigation Systems", 2nd ed., 2013, sec. 4.4, the
// accelerometer and gyro error models without the gyro g-sensitivity), for
// sample k at time t_k covering the interval (t_k - dt_k, t_k]:
//
//   f_meas = (I + S_a + M_a) f_true + b_a(t_k) + n_a
//   w_meas = (I + S_g + M_g) w_true + b_g(t_k) + n_g
//
//   S = diag(s_x, s_y, s_z), s_i ~ N(0, scale_ppm * 1e-6)          per run, per axis
//   M: zero diagonal, six independent m_ij ~ N(0, misalignment)     per run
//      (m_ij couples the true component j into sensor axis i: a general
//      small-angle non-orthogonality, not a rotation, so m_ij != -m_ji)
//   b(t_k) = b0 + b_rw(t_k), b0 ~ N(0, bias) per axis               per run (turn-on bias)
//   b_rw(t_k) = b_rw(t_{k-1}) + sigma_rw sqrt(dt_k) N(0, 1)         per sample (Wiener process)
//      with b_rw = 0 at the start of the first interval, so Var b_rw(t_k) =
//      sigma_rw^2 (sum of dt up to k) = sigma_rw^2 k dt at a constant rate
//   n ~ N(0, N / sqrt(dt_k)) per axis                               per sample
//      N the white-noise density: velocity random walk (accelerometer,
//      m/s/sqrt(s) = m/s^2/sqrt(Hz)) or angle random walk (gyro, rad/sqrt(s)).
//      The discrete-time sigma of a white noise of density N sampled over dt
//      is N / sqrt(dt) (IEEE Std 952-1997, Annex C; the same discretisation
//      as the Kalibr IMU noise model, sigma_d = sigma / sqrt(dt) and
//      sigma_bd = sigma_b sqrt(dt)).
//
// Increments over the interval: dv_B = f_meas dt_k and dtheta_B = w_meas dt_k
// (the truth is held over the interval: rectangle rule, no coning or sculling
// corrections), so the white noise on an increment is N sqrt(dt_k), a
// velocity or angle random walk. dt_k is the time since the previous sample;
// for the first sample it is the configured period 1/rate_hz.
//
// Quantisation (off by default, LSB = 0): with an LSB q > 0 each increment is
// rounded to a multiple of q, the rounding residual carried into the next
// sample (the sum of the output increments tracks the sum of the unquantised
// ones within q/2), and the rates are the quantised increments / dt_k.
//
// Default values (ImuConfig): the navigation-grade, LN-200-class datasheet
// values of REFERENCE.md (gyro bias 1 deg/h, ARW 0.07 deg/sqrt(h);
// accelerometer bias 300 ug, VRW 50 ug/sqrt(Hz); scale factor 300 ppm). The
// misalignment (20 arcsec, about 0.1 mrad) and the bias random walks
// (1 ug/sqrt(s), 0.005 deg/h/sqrt(s): a 1-sigma drift after 600 s of about a
// tenth of the turn-on bias) are assumed values; REFERENCE.md gives none.
// 1 ug = 9.80665e-6 m/s^2 (standard gravity).
//
// Random draws, all from the one stream given to the constructor, in this
// order. Per run (constructor): accelerometer bias (x, y, z), scale factor
// (x, y, z), misalignment (m_01, m_02, m_10, m_12, m_20, m_21), then the same
// nine for the gyro. Per sample: accelerometer white noise (x, y, z),
// accelerometer bias-walk step (x, y, z), gyro white noise (x, y, z), gyro
// bias-walk step (x, y, z). Every draw is made whatever the configured sigmas
// (a zero sigma gives exactly zero), so the stream stays aligned in time.
//
// The measurement carries no truth; the drawn error state (ImuErrors) is
// available separately, for the recorder and the scorers.

#include <Eigen/Core>

#include <filesystem>
#include <string>

#include "core/config.h"
#include "core/measurement.h"
#include "core/rng.h"
#include "core/sim_time.h"

namespace trnsim {

/// One micro-g in m/s^2 (standard gravity 9.80665 m/s^2).
constexpr double kMicroG_mps2 = 9.80665e-6;

/// IMU error budget in datasheet units (the key names carry them). Every sigma
/// is a 1-sigma value per axis. YAML: data/sensors/imu.yaml.
struct ImuConfig {
  std::string name = "imu";
  double rate_hz = 100.0;  ///< sample rate (the scheduler uses it)

  double accel_bias_ug = 300.0;             ///< turn-on bias b0_a [ug]
  double accel_bias_rw_ug_per_rts = 1.0;    ///< bias random walk sigma_rw [ug/sqrt(s)]
  double accel_vrw_ug_per_rthz = 50.0;      ///< white-noise density (VRW) [ug/sqrt(Hz)]
  double accel_scale_ppm = 300.0;           ///< scale factor s_i [ppm]
  double accel_misalignment_arcsec = 20.0;  ///< off-diagonal m_ij [arcsec]
  double accel_dv_lsb_mps = 0.0;            ///< delta-velocity LSB [m/s]; 0 = no quantisation

  double gyro_bias_deg_per_h = 1.0;               ///< turn-on bias b0_g [deg/h]
  double gyro_bias_rw_deg_per_h_per_rts = 0.005;  ///< bias random walk [deg/h/sqrt(s)]
  double gyro_arw_deg_per_rth = 0.07;             ///< white-noise density (ARW) [deg/sqrt(h)]
  double gyro_scale_ppm = 300.0;                  ///< scale factor [ppm]
  double gyro_misalignment_arcsec = 20.0;         ///< off-diagonal m_ij [arcsec]
  double gyro_dtheta_lsb_rad = 0.0;               ///< delta-angle LSB [rad]; 0 = no quantisation

  /// Throws ConfigError naming the key for a negative, non-finite or too large
  /// sigma, a rate outside (0, 10000] Hz or an empty name.
  void Validate() const;
};

/// Reads every key of ImuConfig from `node` (all optional), validates them and
/// calls Finish(), so an unknown key fails. Errors name file, line and key.
ImuConfig LoadImuConfig(const ConfigNode& node);
ImuConfig LoadImuConfigFile(const std::filesystem::path& path);

/// The error budget of an ImuConfig in SI units (the filter's process-noise
/// densities come from here).
struct ImuSigmas {
  double accel_bias_mps2 = 0.0;
  double accel_bias_rw_mps2_per_rts = 0.0;
  double accel_vrw_mps_per_rts = 0.0;  ///< = m/s^2/sqrt(Hz)
  double accel_scale = 0.0;            ///< dimensionless
  double accel_misalignment_rad = 0.0;
  double accel_dv_lsb_mps = 0.0;
  double gyro_bias_radps = 0.0;
  double gyro_bias_rw_radps_per_rts = 0.0;
  double gyro_arw_rad_per_rts = 0.0;  ///< = rad/s/sqrt(Hz)
  double gyro_scale = 0.0;
  double gyro_misalignment_rad = 0.0;
  double gyro_dtheta_lsb_rad = 0.0;
};
ImuSigmas ToImuSigmas(const ImuConfig& config);

/// The drawn error state of one IMU (truth, for the recorder and the scorers).
struct ImuErrors {
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();         ///< b0_a (per run)
  Eigen::Vector3d accel_bias_drift_mps2 = Eigen::Vector3d::Zero();   ///< b_rw,a at the last sample
  Eigen::Vector3d accel_scale = Eigen::Vector3d::Zero();             ///< diagonal of S_a
  Eigen::Matrix3d accel_misalignment_rad = Eigen::Matrix3d::Zero();  ///< M_a (zero diagonal)
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();         ///< b0_g (per run)
  Eigen::Vector3d gyro_bias_drift_radps = Eigen::Vector3d::Zero();   ///< b_rw,g at the last sample
  Eigen::Vector3d gyro_scale = Eigen::Vector3d::Zero();              ///< diagonal of S_g
  Eigen::Matrix3d gyro_misalignment_rad = Eigen::Matrix3d::Zero();   ///< M_g (zero diagonal)

  /// I + S_a + M_a and I + S_g + M_g.
  Eigen::Matrix3d accel_matrix() const;
  Eigen::Matrix3d gyro_matrix() const;
  /// b_a(t) and b_g(t) at the last sample: turn-on bias plus drift.
  Eigen::Vector3d accel_total_bias_mps2() const { return accel_bias_mps2 + accel_bias_drift_mps2; }
  Eigen::Vector3d gyro_total_bias_radps() const { return gyro_bias_radps + gyro_bias_drift_radps; }
};

// ImuMeasurement (core/measurement.h): t is the end of the sample interval, dt_s
// its length (t - previous t; the period for the first); accel_sigma_mps2 and
// gyro_sigma_radps are the per-sample white noise N / sqrt(dt), with the
// quantisation noise (LSB / dt) / sqrt(12) added in quadrature when
// quantisation is on. Bias, scale factor and misalignment are not included:
// they are states for the filter (ImuSigmas).

class Imu {
 public:
  /// Validates `config` (ConfigError naming the key) and draws the per-run
  /// errors from `rng`; per-sample draws come from the same stream later.
  Imu(const ImuConfig& config, Rng rng);

  /// One sample at `t` from the truth specific force and angular rate in B.
  /// Advances the bias random walks and the stream. Times must increase
  /// strictly from call to call.
  ImuMeasurement CalcMeasurement(SimTime t, const Eigen::Vector3d& f_true_B_mps2,
                                 const Eigen::Vector3d& w_true_IB_B_radps);

  const ImuErrors& errors() const { return errors_; }
  const ImuConfig& config() const { return config_; }
  const ImuSigmas& sigmas() const { return sigmas_; }
  /// The configured sample period, 1/rate_hz rounded to a microsecond.
  SimTime period() const { return period_; }

 private:
  ImuConfig config_;
  ImuSigmas sigmas_;
  Rng rng_;
  SimTime period_;
  ImuErrors errors_;
  Eigen::Matrix3d accel_error_matrix_ = Eigen::Matrix3d::Zero();  ///< S_a + M_a
  Eigen::Matrix3d gyro_error_matrix_ = Eigen::Matrix3d::Zero();   ///< S_g + M_g
  Eigen::Vector3d dv_residual_mps_ = Eigen::Vector3d::Zero();     ///< quantisation carry
  Eigen::Vector3d dtheta_residual_rad_ = Eigen::Vector3d::Zero();
  bool has_last_ = false;
  SimTime last_t_;
};

}  // namespace trnsim

#pragma once
// The navigation filter of the flight software (scenario `nav: {mode:
// filter}`): a NavSource that fuses the IMU, the altimeter, the velocimeter
// and the terrain-relative fixes into the estimate guidance flies on. It knows
// no simulator: it reads the measurements (core/measurement.h), the onboard
// map and its own onboard gravity model, never truth.
//
// State (estimator `ekf`, nav/ekf.h, or `smoother`, nav/smoother.h; the
// measurement models both use are in nav/nav_models.h), 20 components:
//   p_MB_M (3), v_MB_M (3)                position and velocity in M
//   b_a_B (3)                             accelerometer bias, in B
//   dg_M (3)                              onboard gravity model's error, in M
//   b_alt, s_alt (2)                      altimeter bias [m] and scale factor
//   b_vel_enu (3), s_vel_enu (3)          velocimeter bias [m/s] and scale factor per component
// Propagation by the IMU's specific force, rotated to M by the attitude the
// flight software commanded (ImuMeasurement::R_MB), with the onboard gravity
// model plus dg_M, the Coriolis and centrifugal terms of the rotating frame M.
// Without IMU samples (the coasts) the specific force is zero.
// The onboard model is of a lower degree than truth. The degrees it leaves
// out are a smooth field along the track, not white noise, so their effect is
// a state: dg_M is a first-order Gauss-Markov process in distance flown over
// the ground (each axis of steady-state sigma gravity_error_sigma_mps2,
// correlation length gravity_error_length_m; over a step h at the speed |v_M|
// in M, dg <- exp(-|v_M| h / L) dg plus noise of variance
// sigma^2 (1 - exp(-2 |v_M| h / L))). Hovering, the error stays what it is.
// The defaults are for the builtin 8 x 8 field flown on degree 4: its degrees
// 5-8 along an equatorial track between 100 km and 2 km altitude have an RMS
// of 1.2-3.1e-4 m/s^2 per axis and fall to 1/e correlation in 320-450 km.
// That field's correlation is smooth (0.99 at 30 km) and its along-track
// component changes sign, so an exponential correlation of the same sigma
// overstates the error's growth; sigma is set below the RMS, from the
// closed-loop campaigns (docs/performance.md, "The gravity error as a state").
// Set both for another truth or onboard degree.
// gravity_noise_mps2 adds white acceleration noise on top.
//
// Updates, each gated on its normalised innovation squared (NIS = y' S^-1 y
// against the chi-square quantile of gate_probability for its dimension):
//   altimeter    slant range along dir_M from the estimated position to the
//                map's plane where the beam meets the onboard map (found by
//                marching along the beam). The plane (normal n) is the map's
//                statistical linearisation over the horizontal uncertainty:
//                fitted by least squares to a 9 x 9 grid of map heights out to
//                +-2 sigma of the horizontal estimate East and North, each
//                weighted by the Gaussian of that sigma (nav/nav_models.h); the
//                weighted RMS of the fit's residuals (the terrain the plane
//                leaves out: the linearisation error) and map_sigma_m enter as
//                noise. (A 3 x 3 grid at 0 and +-1 sigma would fit the chance
//                slope of nine heights hundreds of metres apart.) Jacobian
//                (altimeter_terrain_slope, the default) through the plane, d r / d p = -n' / (n'
//                d): the slopes give horizontal information (terrain-relative altimetry), which can
//                still lock onto a wrong terrain feature when the horizontal uncertainty spans
//                several (without TRN, 12 of 100 closed_loop_lsam runs end more than 50 m off;
//                24 with a 3 x 3 grid). Without it, along the local vertical u, -u'
//                / (u' d), with the plane's height change over the horizontal 1-sigma as further
//                noise: no lock, but the terrain errors, correlated from sample to sample, move the
//                horizontal estimate through its correlation with the vertical,
//                and guidance chases it (touchdown horizontal speeds near 2 m/s);
//   velocimeter  the ENU velocity at the estimated position;
//   trn          the camera position of a TrnFixMeasurement, with its covariance
//                (the lever arm p_BS_B rotated by the last known attitude).
// Reset to the fixes (nav/reacquire.h, trn_reset_after): an estimate that is
// off and overconfident refuses every fix at its gate and never recovers.
// After trn_reset_after consecutive fixes refused by the gate whose
// innovations agree with one another (each pair within the gate for the sum
// of their covariances), the position is moved by the last innovation and
// its covariance becomes the last fix's (the velocity and the biases kept);
// updates() records it as type `reset`.
// Every update, accepted or not, is kept in updates() with the reason of a
// rejection (nav/updates.csv of a run).
//
// The initial knowledge (orbit determination) is handed to Initialize() by
// the simulator, which draws the error from its own seeded streams; before
// the first Initialize() the estimate is not valid. A second Initialize()
// (a state-vector update) replaces position, velocity and their covariance
// and keeps the sensor-bias estimates.
//
// Scenario block (every key optional; defaults below):
//   nav:
//     mode: filter
//     estimator: ekf                       # or smoother
//     baseline: none                       # ekf, smoother or none: a second estimator fed
//                                          # the same measurements beside the flying one,
//                                          # the comparison in the run's plots and summary;
//                                          # default ekf for estimator smoother, else none
//     smoother: {keyframe_rate_hz: 2, window_keyframes: 20, coast_keyframe_period_s: 10,
//                huber_sigma: 3, max_iterations: 10}   # estimator smoother only
//     initial_knowledge: {along_track_m: 300, cross_track_m: 100, radial_m: 50, velocity_mps: 0.1}
//     gravity_degree: 4                    # onboard gravity model (truth: the scenario's)
//     gravity_error_sigma_mps2: 1.2e-4     # the missing degrees' error, 1 sigma per axis
//     gravity_error_length_m: 4.0e5        # and its correlation length along the track
//                                          # (0 sigma: no such state)
//     gravity_noise_mps2: 3.0e-4           # white acceleration noise [m/s^2/sqrt(Hz)]
//     accel_bias_sigma_mps2: 2.94e-3       # prior (300 ug)
//     accel_bias_walk_mps2_rts: 1.0e-4     # random walk of the estimated bias
//                                          # (absorbs the scale factor); > 0 for the smoother
//     altimeter_bias_sigma_m: 0.5
//     altimeter_scale_sigma: 0.001
//     velocimeter_bias_sigma_mps: 0.1
//     velocimeter_scale_sigma: 0.001
//     velocimeter_bias_walk_mps_rts: 0.0   # EKF only (the smoother holds it constant)
//     map_sigma_m: 2.0                     # vertical error of the onboard map
//     altimeter_terrain_slope: true        # Jacobian through the map's plane (above)
//     gate_probability: 0.9999             # NIS above this chi-square quantile: rejected
//     trn_reset_after: 3                   # gated, consistent TRN fixes before a reset (0: never)

#include <Eigen/Core>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "env/gravity.h"
#include "env/terrain.h"
#include "nav/nav_source.h"

namespace trnsim {

/// Scenario `nav.estimator`.
enum class NavEstimator {
  kEkf,       ///< extended Kalman filter (nav/ekf.h)
  kSmoother,  ///< sliding-window fixed-lag smoother on Ceres (nav/smoother.h)
};
std::string NavEstimatorToString(NavEstimator estimator);
/// Inverse of NavEstimatorToString; returns false for an unknown name.
bool StringToNavEstimator(std::string_view name, NavEstimator* estimator);

/// Initial knowledge (orbit determination), 1-sigma, in the radial /
/// along-track / cross-track frame of the state.
struct InitialKnowledgeConfig {
  double along_track_m = 300.0;
  double cross_track_m = 100.0;
  double radial_m = 50.0;
  double velocity_mps = 0.1;  ///< per axis
};

/// Covariance of (p_MB_M, v_MB_M) for `k` at the state (p, v): radial along
/// p, cross-track along p x v, along-track completing the right-handed frame.
Eigen::Matrix<double, 6, 6> CalcInitialKnowledgeCovariance(const InitialKnowledgeConfig& k,
                                                           const Eigen::Vector3d& p_MB_M,
                                                           const Eigen::Vector3d& v_MB_M);

/// Scenario `nav.smoother` (estimator `smoother`, nav/smoother.h).
struct SmootherConfig {
  /// Keyframes per second while the IMU runs, in [1, 50]; one solve per keyframe.
  double keyframe_rate_hz = 2.0;
  /// Keyframes in the window, in [2, 200]; the oldest is marginalised.
  int window_keyframes = 20;
  /// Keyframe spacing in the coasts without IMU [s], in [1, 600].
  double coast_keyframe_period_s = 10.0;
  /// Huber loss on the whitened measurement residuals (a residual beyond
  /// this many sigmas weighs linearly), > 0.
  double huber_sigma = 3.0;
  /// Gauss-Newton (Levenberg-Marquardt) iterations per solve, in [1, 100].
  int max_iterations = 10;
};

struct NavFilterConfig {
  NavEstimator estimator = NavEstimator::kEkf;
  /// The baseline estimator run beside the flying one (never the same kind);
  /// nullopt: none.
  std::optional<NavEstimator> baseline;
  SmootherConfig smoother;
  InitialKnowledgeConfig initial_knowledge;
  int gravity_degree = 4;
  /// The Gauss-Markov gravity error dg_M (above): 1 sigma per axis [m/s^2]
  /// and correlation length over the ground [m].
  double gravity_error_sigma_mps2 = 1.2e-4;
  double gravity_error_length_m = 4.0e5;
  double gravity_noise_mps2 = 3.0e-4;
  double accel_bias_sigma_mps2 = 2.94e-3;
  double accel_bias_walk_mps2_rts = 1.0e-4;
  double altimeter_bias_sigma_m = 0.5;
  double altimeter_scale_sigma = 0.001;
  double velocimeter_bias_sigma_mps = 0.1;
  double velocimeter_scale_sigma = 0.001;
  double velocimeter_bias_walk_mps_rts = 0.0;
  double map_sigma_m = 2.0;
  /// Altimeter Jacobian through the map's plane (terrain-relative horizontal
  /// information) instead of the local vertical.
  bool altimeter_terrain_slope = true;
  double gate_probability = 0.9999;
  /// Consecutive TRN fixes refused by the gate, agreeing with one another,
  /// after which the position is reset to the fixes (0: never; above).
  int trn_reset_after = 3;
};

/// Reads and validates every key of `nav` except `mode` (ConfigError naming
/// the key). `nav` is the scenario's `nav:` mapping; Finish() is the caller's.
NavFilterConfig LoadNavFilterConfig(const ConfigNode& nav);
/// The keys of `config` as the inside of a YAML flow mapping ("estimator:
/// ekf, initial_knowledge: {...}, ..."), every value written back.
std::string FormatNavFilterConfig(const NavFilterConfig& config);

/// One measurement update, accepted or not.
struct NavUpdateRecord {
  double t_s = 0.0;
  std::string type;    ///< altimeter, velocimeter, trn
  std::string sensor;  ///< the measurement's sensor name
  int dim = 0;         ///< innovation dimension (0 for an invalid measurement)
  Eigen::Vector3d innovation = Eigen::Vector3d::Zero();  ///< first dim components used
  double nis = 0.0;
  bool accepted = false;
  std::string reason;  ///< why rejected; empty when accepted
};

struct NavUpdateCounts {
  long accepted = 0;
  long rejected = 0;  ///< valid measurements refused (gate, geometry)
  long invalid = 0;   ///< measurements flagged invalid by the sensor (dropouts)
};

class NavFilter : public NavSource {
 public:
  /// The knowledge at t_s: position, velocity and their covariance.
  virtual void Initialize(double t_s, const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& v_MB_M,
                          const Eigen::Matrix<double, 6, 6>& covariance) = 0;
  virtual const std::vector<NavUpdateRecord>& updates() const = 0;
  /// The full state (layout above) and its covariance at the filter's time.
  virtual Eigen::VectorXd state() const = 0;
  virtual Eigen::MatrixXd state_covariance() const = 0;
  /// Accepted / rejected / invalid updates per type.
  std::map<std::string, NavUpdateCounts> CountUpdates() const;
};

/// The NIS of one update type, over its accepted updates: mean NIS and the
/// 95 % band of that mean for a consistent filter (the sum of N independent
/// NIS is chi-square with the sum of their dimensions as degrees of freedom).
struct NisSummary {
  long count = 0;               ///< accepted updates
  double dof_per_update = 0.0;  ///< mean innovation dimension
  double mean = 0.0;
  double band_lo = 0.0;
  double band_hi = 0.0;
  bool in_band() const { return mean >= band_lo && mean <= band_hi; }
};
/// Per update type (altimeter, velocimeter, trn); types without an accepted
/// update are left out.
std::map<std::string, NisSummary> SummarizeNis(const std::vector<NavUpdateRecord>& updates);

/// The estimator of `config`. The references must outlive the filter.
std::unique_ptr<NavFilter> MakeNavFilter(const NavFilterConfig& config,
                                         const GravityModel& onboard_gravity,
                                         const TerrainSource& onboard_map);

/// Quantile of chi-square(dof) at `probability` (exact for dof 1 to 3, the
/// Wilson-Hilferty approximation above).
double CalcChiSquareQuantile(int dof, double probability);

}  // namespace trnsim

#pragma once
// The sliding-window (fixed-lag) smoother of the navigation (scenario `nav:
// {mode: filter, estimator: smoother}`), solved with Ceres (inside
// nav/smoother.cpp only). State, models and updates are those of
// nav/nav_filter.h, shared with the EKF (nav/nav_models.h).
//
// Variables: one keyframe every 1 / smoother.keyframe_rate_hz seconds while
// the IMU runs (every coast_keyframe_period_s in the coasts), each holding
// position, velocity, accelerometer bias and the Gauss-Markov gravity error
// (12); one block for the window's altimeter bias and scale and velocimeter
// bias and scale (8), constant over the window (the velocimeter bias walk,
// an EKF option, is not modelled). Each block is an offset from a nominal
// value folded in after every solve, so that Ceres works in metres, not in
// Moon-centred coordinates.
//
// Factors:
//   motion      between consecutive keyframes, from the IMU preintegrated
//               over the interval: with the attitude known (the commanded
//               one, ImuMeasurement::R_MB), dv = sum R_MB f_B dt and
//               dp = sum of its integral are exact and linear in the bias
//               (d/db_a = -sum R_MB dt and its integral). Gravity (the
//               onboard model), Coriolis and centrifugal terms enter by
//               Heun's rule in chunks of at most 1 s: a0 at the start, a1 at
//               the predicted end; v1 = v0 + T (a0 + a1) / 2 + dv,
//               p1 = p0 + v0 T + T^2 (2 a0 + a1) / 6 + dp, the gravity error
//               dg held over each chunk (dv += dg T, dp += dg T^2 / 2) and
//               decaying at its end. Weighted by the process noise of the
//               interval (the EKF's densities), the bias random walk and the
//               gravity error's Gauss-Markov noise;
//   altimeter,  attached to the keyframe before the measurement, through the
//   velocimeter, interval's preintegration up to the measurement time
//   trn         (linearised: the partial interval is at most one keyframe
//               spacing); the measurement models of nav/nav_models.h, with
//               the process noise of the partial interval added to R. The
//               altimeter is re-linearised (range and plane again) when an
//               iteration moves its footprint by more than a quarter of the
//               plane's baseline. Huber loss (huber_sigma) on each;
//   prior       the marginalised past: when the window holds more than
//               window_keyframes keyframes, the oldest is marginalised with
//               its factors into a Gaussian on the next keyframe and the
//               calibration block (Schur complement of the factors'
//               Jacobians, evaluated by Ceres at the current estimate).
//
// Between solves the head of the window runs as the EKF does: it propagates
// on each IMU sample and takes each accepted measurement as a Kalman update,
// so that gating (Mahalanobis, gate_probability, with the reason logged), the
// estimate guidance flies on and the update records see every measurement at
// once. Each new keyframe then solves the window (Levenberg-Marquardt, sparse
// normal Cholesky, at most max_iterations; it stops once a step changes the
// cost by less than 1e-6 of itself, or by less than 1e-6 in chi-square units) and the head restarts
// from the solved newest keyframe, its covariance the marginal of the window's information J' J
// (Jacobi-scaled, Cholesky) on the newest keyframe and the calibration block: ceres::Covariance
// orders the blocks by address, which would change the last bits from run to run. A keyframe with
// no measurement since the last solve needs no solve: the newest state and its covariance are
// propagated (the window stays at its optimum).
//
// Measurements time-stamped before the newest keyframe (late TRN fixes)
// attach to the keyframe before their time if it is still in the window.
//
// Window: 20 keyframes at 2 Hz (10 s) by default: it spans two TRN frames
// (0.2 Hz) and the altimeter's terrain profile over which its slopes can be
// re-linearised, while a solve stays in the low milliseconds
// (docs/performance.md).

#include <memory>
#include <string>
#include <vector>

#include "nav/nav_filter.h"

namespace trnsim {

struct SmootherStats {
  long keyframes = 0;
  long solves = 0;
  long marginalized = 0;
  long iterations = 0;             ///< Levenberg-Marquardt iterations over every solve
  double solve_seconds = 0.0;      ///< Ceres solves and covariance, total
  double max_solve_seconds = 0.0;  ///< the longest one
  int window = 0;                  ///< keyframes in the window now
};

class Smoother final : public NavFilter {
 public:
  /// The references must outlive the smoother.
  Smoother(const NavFilterConfig& config, const GravityModel& onboard_gravity,
           const TerrainSource& onboard_map);
  ~Smoother() override;

  std::string name() const override { return "smoother"; }
  void Process(const Measurement& measurement) override;
  NavEstimate CalcEstimate(double t_s) override;
  void Initialize(double t_s, const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& v_MB_M,
                  const Eigen::Matrix<double, 6, 6>& covariance) override;
  const std::vector<NavUpdateRecord>& updates() const override;
  Eigen::VectorXd state() const override;
  Eigen::MatrixXd state_covariance() const override;
  const SmootherStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trnsim

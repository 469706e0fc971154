#pragma once
// What the flight software knows about the vehicle: the navigation estimate,
// produced by a NavSource (nav/nav_source.h) from measurements only. Guidance
// reads this struct, never truth.

#include <Eigen/Core>

namespace trnsim {

struct NavEstimate {
  /// Time of the estimate [s since the epoch]. Double, not SimTime: onboard
  /// phase changes are located between microsecond ticks.
  double t_s = 0.0;
  Eigen::Vector3d p_MB_M = Eigen::Vector3d::Zero();  ///< position in M [m]
  Eigen::Vector3d v_MB_M = Eigen::Vector3d::Zero();  ///< velocity relative to M, in M [m/s]
  /// Covariance of (p_MB_M, v_MB_M) [m^2, m^2/s, m^2/s^2]; zero for perfect navigation.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double mass_kg = 0.0;
  /// False before the source has an estimate (or after it lost it).
  bool valid = false;

  /// Three-sigma bounds of the six states (square roots of the diagonal, times 3).
  Eigen::Matrix<double, 6, 1> CalcThreeSigma() const {
    return 3.0 * covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  }
};

}  // namespace trnsim

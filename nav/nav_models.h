#pragma once
// The measurement models both estimators share (nav/ekf.h, nav/smoother.h),
// on the 20-component state of nav/nav_filter.h: each linearises one
// measurement at a state, giving the innovation y = z - h(x), its Jacobian H
// and its noise covariance R (the models themselves: nav/nav_filter.h).

#include <Eigen/Core>

#include <string>

#include "core/measurement.h"
#include "env/terrain.h"
#include "nav/nav_filter.h"

namespace trnsim::navmodel {

inline constexpr int kN = 20;
enum Index : int {
  kP = 0,
  kV = 3,
  kBa = 6,
  kDg = 9,
  kBalt = 12,
  kSalt = 13,
  kBvel = 14,
  kSvel = 17
};

/// The Gauss-Markov gravity error over a step of h seconds at the speed
/// |v_M|: its transition exp(-|v_M| h / L) and the variance per axis that the
/// step adds, sigma^2 (1 - exp(-2 |v_M| h / L)) (nav/nav_filter.h).
struct GravityErrorStep {
  double phi = 1.0;
  double q = 0.0;
};
GravityErrorStep CalcGravityErrorStep(const NavFilterConfig& config, double speed_mps, double h_s);
using StateVector = Eigen::Matrix<double, kN, 1>;
using StateMatrix = Eigen::Matrix<double, kN, kN>;
/// The states the motion changes (p, v, b_a, dg: rows 0-11); the sensor
/// calibration after them keeps its value over a propagation.
inline constexpr int kKin = 12;
using KinMatrix = Eigen::Matrix<double, kKin, kKin>;

/// P <- F P F' + Q for F = [Phi 0; 0 I] and Q = [Q_kin 0; 0 0], by blocks
/// (under a third of the full products' multiplications).
void PropagateCovariance(const KinMatrix& Phi, const KinMatrix& Q_kin, StateMatrix* P);

/// A linearised measurement; `why` is non-empty when there is none (the
/// record's reason), in which case the rest is unset.
template <int M>
struct Linearization {
  std::string why;
  Eigen::Matrix<double, M, 1> y = Eigen::Matrix<double, M, 1>::Zero();
  Eigen::Matrix<double, M, kN> H = Eigen::Matrix<double, M, kN>::Zero();
  Eigen::Matrix<double, M, M> R = Eigen::Matrix<double, M, M>::Zero();
};

/// Slant range from p_MB_M along the unit direction dir_M to the map's plane
/// where the beam meets `map`, and the plane's outward normal in M. The plane
/// is the statistical linearisation of the map over the horizontal
/// uncertainty: fitted by least squares to a 9 x 9 grid of heights out to
/// +-2 baselines (baseline_e_m East, baseline_n_m North, at least the map's
/// post spacing), each weighted by a unit Gaussian of the baseline, so that
/// with a position known to hundreds of metres the plane is the terrain's
/// regional trend, not the chance slope of a few heights. With
/// `roughness_m`, also the weighted RMS of the fit's residuals: the terrain
/// the plane does not describe. Returns an empty string on success, else why
/// there is no range.
std::string CalcRangeToMap(const TerrainSource& map, const Eigen::Vector3d& p_MB_M,
                           const Eigen::Vector3d& dir_M, double baseline_e_m, double baseline_n_m,
                           double* range_m, Eigen::Vector3d* normal_M,
                           double* roughness_m = nullptr);

/// Why a measurement cannot enter an update, or "" when it can: a dropout
/// (valid = false), a non-finite value, a fix without a covariance. Both
/// estimators record it as an invalid update with this reason.
std::string DescribeUnusable(const AltimeterMeasurement& m);
std::string DescribeUnusable(const VelocimeterMeasurement& m);
std::string DescribeUnusable(const TrnFixMeasurement& m);

/// The altimeter's slant range at the state x with position covariance P_pos
/// (the plane is fitted over its horizontal 1-sigmas); `dt_since_last_s` is
/// the time since the previous altimeter update (0 for the first), which sets
/// how often the residual terrain error repeats.
Linearization<1> LinearizeAltimeter(const NavFilterConfig& config, const TerrainSource& map,
                                    const StateVector& x, const Eigen::Matrix3d& P_pos,
                                    double dt_since_last_s, const AltimeterMeasurement& m);

/// The velocimeter's ENU velocity at the state x.
Linearization<3> LinearizeVelocimeter(const StateVector& x, const VelocimeterMeasurement& m);

/// A TRN fix of the camera position, as the vehicle position through the
/// lever arm on the attitude R_MB.
Linearization<3> LinearizeTrnFix(const StateVector& x, const Eigen::Matrix3d& R_MB,
                                 const TrnFixMeasurement& m);

}  // namespace trnsim::navmodel

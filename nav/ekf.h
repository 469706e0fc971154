#pragma once
// The extended Kalman filter of the navigation (scenario `nav: {mode: filter,
// estimator: ekf}`); the state, the models and the updates are those of
// nav/nav_filter.h.
//
// Time handling: the filter's state lives at the time of the last processed
// measurement. An IMU sample (t_k, covering (t_k - dt, t_k]) propagates the
// state from the filter's time to t_k with its mean specific force dv_B / dt;
// an aiding measurement first propagates to its time with the specific force
// of the last IMU sample held (zero when no IMU sample came in the last 2.5
// periods: the coasts). CalcEstimate(t) predicts a copy of the state to t
// while the IMU is running (so that the next IMU sample propagates over its
// whole interval), and propagates the state itself otherwise (the long
// coasts, where nothing else moves it on). Propagation substeps are at most
// 1 s: RK4 for position and velocity, the transition matrix to second order
// (the gravity error's own transition exact).

#include <Eigen/Core>

#include <string>
#include <vector>

#include "nav/nav_filter.h"
#include "nav/nav_models.h"

namespace trnsim {

class Ekf final : public NavFilter {
 public:
  // The state layout of nav/nav_models.h.
  static constexpr int kN = navmodel::kN;
  using StateVector = navmodel::StateVector;
  using StateMatrix = navmodel::StateMatrix;

  /// The references must outlive the filter.
  Ekf(const NavFilterConfig& config, const GravityModel& onboard_gravity,
      const TerrainSource& onboard_map);

  std::string name() const override { return "ekf"; }
  void Process(const Measurement& measurement) override;
  NavEstimate CalcEstimate(double t_s) override;
  void Initialize(double t_s, const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& v_MB_M,
                  const Eigen::Matrix<double, 6, 6>& covariance) override;
  const std::vector<NavUpdateRecord>& updates() const override { return updates_; }
  Eigen::VectorXd state() const override { return x_; }
  Eigen::MatrixXd state_covariance() const override { return P_; }
  double time_s() const { return t_; }

  /// navmodel::CalcRangeToMap (nav/nav_models.h) on the onboard map.
  std::string CalcRangeToMap(const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& dir_M,
                             double baseline_e_m, double baseline_n_m, double* range_m,
                             Eigen::Vector3d* normal_M, double* roughness_m = nullptr) const;

 private:
  struct Held {
    Eigen::Vector3d f_B = Eigen::Vector3d::Zero();
    bool imu = false;  ///< whether the accelerometer drives the propagation
  };
  void Propagate(double t_to_s, const Held& held, StateVector* x, StateMatrix* P) const;
  void PropagateTo(double t_s);
  Held HeldForce(double t_s) const;
  void ProcessImu(const ImuMeasurement& m);
  void ProcessAltimeter(const AltimeterMeasurement& m);
  void ProcessVelocimeter(const VelocimeterMeasurement& m);
  void ProcessTrnFix(const TrnFixMeasurement& m);
  void RecordInvalid(const char* type, const MeasurementHeader& h, const std::string& reason);
  template <int M>
  void Update(const char* type, const MeasurementHeader& h, const Eigen::Matrix<double, M, 1>& y,
              const Eigen::Matrix<double, M, kN>& H, const Eigen::Matrix<double, M, M>& R);

  NavFilterConfig config_;
  const GravityModel& gravity_;
  const TerrainSource& map_;
  double gates_[4];
  bool initialized_ = false;
  double t_ = 0.0;
  StateVector x_ = StateVector::Zero();
  StateMatrix P_ = StateMatrix::Zero();
  // The last IMU sample: attitude, specific force, time, interval, noise.
  Eigen::Matrix3d R_MB_ = Eigen::Matrix3d::Identity();
  bool have_attitude_ = false;
  Eigen::Vector3d f_B_ = Eigen::Vector3d::Zero();
  double imu_t_ = -1.0e300;
  double imu_dt_ = 0.0;
  Eigen::Vector3d accel_density_ = Eigen::Vector3d::Zero();  ///< white-noise density per axis
  double last_altimeter_t_ = -1.0e300;
  std::vector<NavUpdateRecord> updates_;
};

}  // namespace trnsim

#pragma once
// Perfect navigation (scenario `nav: {mode: perfect}`): the estimate is a copy
// of truth with zero covariance. It lives in sim/ because it reads truth; the
// flight software sees it only through the NavSource interface.
//
// With a knowledge error (set_error) the estimate is truth plus a constant
// offset in position and velocity, and the source no longer counts as
// continuous: the flight software then checks its gates at its steps, as it
// does for a filter. Studies of guidance sensitivity and the tests of the
// onboard decisions use it.

#include <functional>
#include <string>

#include "nav/nav_source.h"
#include "sim/integrator.h"

namespace trnsim {

class PerfectNav final : public NavSource {
 public:
  /// `truth(t_s)` returns the truth state at t_s (the simulator's current
  /// state, or its dense output).
  explicit PerfectNav(std::function<SimState(double t_s)> truth) : truth_(std::move(truth)) {}
  std::string name() const override { return "perfect"; }
  void Process(const Measurement& /*measurement*/) override { ++processed_; }
  NavEstimate CalcEstimate(double t_s) override {
    NavEstimate e = EstimateFromState(t_s, truth_(t_s));
    e.p_MB_M += dp_M_;
    e.v_MB_M += dv_M_;
    return e;
  }
  bool is_continuous() const override { return continuous_; }
  /// A constant knowledge error (estimate minus truth) in M.
  void set_error(const Eigen::Vector3d& dp_M, const Eigen::Vector3d& dv_M) {
    dp_M_ = dp_M;
    dv_M_ = dv_M;
    continuous_ = false;
  }
  long processed() const { return processed_; }

  /// The estimate of a truth state.
  static NavEstimate EstimateFromState(double t_s, const SimState& y) {
    NavEstimate nav;
    nav.t_s = t_s;
    nav.p_MB_M = y.head<3>();
    nav.v_MB_M = y.segment<3>(3);
    nav.mass_kg = y[6];
    nav.valid = true;
    return nav;
  }

 private:
  std::function<SimState(double)> truth_;
  Eigen::Vector3d dp_M_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dv_M_ = Eigen::Vector3d::Zero();
  bool continuous_ = true;
  long processed_ = 0;
};

}  // namespace trnsim

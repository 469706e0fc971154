#pragma once
// Reset to the TRN fixes: a NavFilter around an estimator that moves the
// position to the fixes when the estimator has refused several in a row.
//
// An estimate that is off and overconfident (a terrain-relative altimeter
// locked onto the wrong crater, say) refuses every TRN fix at its gate: each
// fix's innovation is far outside the small covariance the estimate claims,
// so the estimate never learns that it is wrong. Fixes from independent
// frames that agree with one another, and all disagree with the estimate in
// the same way, say that the estimate is wrong, not the fixes. After
// `trn_reset_after` consecutive fixes refused by the gate (NavUpdateRecord
// reason "gate: ...") whose innovations agree pairwise (consecutive pairs:
// (y_i - y_j)' (R_i + R_j)^-1 (y_i - y_j) below the gate's chi-square
// quantile for 3 dimensions), the estimator is re-initialised at the time of
// the latest measurement with the position moved by the last fix's
// innovation and the position covariance set to that fix's (velocity and its
// covariance, and the sensor biases, kept; NavFilter::Initialize). The reset
// is an update record of type `reset` (dimension 0: no NIS), accepted, whose
// reason names the fixes. A fix that fails for another reason ends the run
// of refusals. Resets happen only before the estimator has accepted a fix
// (since its last Initialize()): once it has taken fixes, a run of fixes off
// in the same way is more likely a fault of the registration (a burst of
// mis-registrations against the same wrong patch) than an estimate that
// moved hundreds of metres against its velocimeter, and the gate keeps
// refusing them.
//
// The wrapper sees what the estimator sees: measurements and its own update
// records, never truth.

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "nav/nav_filter.h"

namespace trnsim {

class TrnResetFilter final : public NavFilter {
 public:
  /// `reset_after` >= 1 refusals; `gate_probability` as the estimator's.
  TrnResetFilter(std::unique_ptr<NavFilter> inner, int reset_after, double gate_probability);

  std::string name() const override { return inner_->name(); }
  void Process(const Measurement& measurement) override;
  NavEstimate CalcEstimate(double t_s) override { return inner_->CalcEstimate(t_s); }
  bool is_continuous() const override { return inner_->is_continuous(); }
  void Initialize(double t_s, const Eigen::Vector3d& p_MB_M, const Eigen::Vector3d& v_MB_M,
                  const Eigen::Matrix<double, 6, 6>& covariance) override;
  const std::vector<NavUpdateRecord>& updates() const override { return updates_; }
  Eigen::VectorXd state() const override { return inner_->state(); }
  Eigen::MatrixXd state_covariance() const override { return inner_->state_covariance(); }

  int resets() const { return resets_; }
  const NavFilter& inner() const { return *inner_; }

 private:
  struct Refused {
    double t_s = 0.0;
    Eigen::Vector3d y = Eigen::Vector3d::Zero();  // fix minus estimate, in M
    Eigen::Matrix3d R = Eigen::Matrix3d::Zero();  // the fix's covariance
  };
  void CopyNewRecords();

  std::unique_ptr<NavFilter> inner_;
  int reset_after_;
  double gate_;  // chi-square(3) quantile
  std::vector<NavUpdateRecord> updates_;
  size_t copied_ = 0;  // inner records copied into updates_
  std::vector<Refused> refused_;
  double latest_t_s_ = 0.0;
  bool anchored_ = false;  // a fix accepted since the last Initialize()
  int resets_ = 0;
};

}  // namespace trnsim

#pragma once
// The flying estimator and a baseline beside it (scenario `nav.baseline`):
// every measurement goes to both, in the same order, and every estimate the
// flight software asks for is asked of both at the same time, so the
// baseline sees exactly what it would see if it flew this trajectory.
// Guidance flies on the flying estimator's estimate only; the baseline's last
// estimate is kept for the recorder (nav/baseline_estimate.csv), which
// compares it with truth as it does the flying one's.

#include <string>

#include "core/measurement.h"
#include "core/nav_estimate.h"
#include "nav/nav_source.h"

namespace trnsim {

class NavTee final : public NavSource {
 public:
  /// Both must outlive the tee.
  NavTee(NavSource& flying, NavSource& baseline) : flying_(flying), baseline_(baseline) {}
  std::string name() const override { return flying_.name(); }
  void Process(const Measurement& measurement) override {
    flying_.Process(measurement);
    baseline_.Process(measurement);
  }
  NavEstimate CalcEstimate(double t_s) override {
    last_baseline_ = baseline_.CalcEstimate(t_s);
    return flying_.CalcEstimate(t_s);
  }
  bool is_continuous() const override {
    return flying_.is_continuous() && baseline_.is_continuous();
  }
  /// The baseline's estimate at the time of the last CalcEstimate().
  const NavEstimate& last_baseline_estimate() const { return last_baseline_; }

 private:
  NavSource& flying_;
  NavSource& baseline_;
  NavEstimate last_baseline_;
};

}  // namespace trnsim

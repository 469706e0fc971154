#pragma once
// The navigation interface of the flight software. A NavSource receives the
// sensors' measurements (core/measurement.h) in time order and produces the
// navigation estimate (core/nav_estimate.h) that guidance flies on. It never
// sees truth: implementations in nav/ read measurements, the onboard map and
// their own models only.
//
// The simulator's `PerfectNav` (sim/perfect_nav.h, scenario `nav: {mode:
// perfect}`) is the one implementation that copies truth; it is a scenario
// switch, built in sim/, where truth lives.
//
// Calling sequence, once per flight-software step at time t:
//   Process(m) for every measurement with m.t <= t not yet delivered, in order;
//   CalcEstimate(t).
// Times never decrease, except for a source whose is_continuous() is true:
// its estimate is a function of time that may be evaluated anywhere (the
// simulator then locates onboard gates by root finding instead of checking
// them at each step).

#include <string>
#include <string_view>

#include "core/measurement.h"
#include "core/nav_estimate.h"

namespace trnsim {

class NavSource {
 public:
  virtual ~NavSource() = default;
  virtual std::string name() const = 0;
  /// Takes one measurement (all earlier measurements have been delivered).
  virtual void Process(const Measurement& measurement) = 0;
  /// The estimate at t_s.
  virtual NavEstimate CalcEstimate(double t_s) = 0;
  /// Whether CalcEstimate may be called at any time, in any order (exact and
  /// continuous in time).
  virtual bool is_continuous() const { return false; }
};

/// Scenario `nav.mode`.
enum class NavMode {
  kPerfect,  ///< the estimate is a copy of truth (sim/perfect_nav.h)
  kFilter,   ///< the navigation filter fuses the measurements
};
std::string NavModeToString(NavMode mode);
/// Inverse of NavModeToString; returns false for an unknown name.
bool StringToNavMode(std::string_view name, NavMode* mode);

}  // namespace trnsim

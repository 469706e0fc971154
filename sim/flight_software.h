#pragma once
// The flight-software step (DESIGN.md, "Flight software and truth"): at each
// step it delivers the measurements published since the last step to its
// subscribers (the navigation source first), takes the navigation estimate,
// makes the onboard decisions on it (the phase gates, a requested divert, the
// engine cut-off at touchdown detection) and asks guidance for the command.
// It reads measurements, the onboard map and its own models only; its inputs
// carry no truth.

#include <Eigen/Core>

#include <functional>
#include <optional>
#include <vector>

#include "core/nav_estimate.h"
#include "env/terrain.h"
#include "guidance/descent_guidance.h"
#include "guidance/phase.h"
#include "nav/nav_source.h"
#include "sim/measurement_bus.h"

namespace trnsim {

class FlightSoftware {
 public:
  /// All references must outlive this object. onboard_map gives the heights
  /// of divert sites.
  FlightSoftware(NavSource& nav, DescentGuidance& guidance, const TerrainSource& onboard_map);

  MeasurementBus& bus() { return bus_; }
  NavSource& nav() { return nav_; }
  DescentGuidance& guidance() { return guidance_; }

  /// Called with every estimate taken (for the recorder).
  void set_estimate_listener(std::function<void(const NavEstimate&)> listener) {
    listener_ = std::move(listener);
  }
  /// The onboard mass, for estimates that carry none (a navigation filter
  /// estimates no mass; perfect navigation copies it).
  void set_mass_source(std::function<double()> mass) { mass_source_ = std::move(mass); }
  /// Asks for a divert to site_en_L once the estimated height above the site
  /// falls through at_height_m (braking or approach).
  void RequestDivertAt(double at_height_m, const Eigen::Vector2d& site_en_L);
  /// Asks for a divert now (e.g. from hazard detection); the result is also
  /// kept in diverts().
  RetargetResult Divert(const Eigen::Vector2d& site_en_L, double t_s);

  /// Starts `phase` at t_s (the estimate at t_s resets guidance's clock).
  void StartPhase(FlightPhase phase, double t_s);
  /// One step at t_s (a tick, or a phase start): measurements up to t_s, the
  /// estimate, the onboard decisions, the command. After the engine cut-off
  /// the command is zero throttle.
  GuidanceCommand Step(double t_s);

  /// The onboard phase-end function (DescentGuidance::CalcPhaseEndFunction)
  /// of the current phase at the estimate `nav`.
  double CalcPhaseEndFunction(const NavEstimate& nav) const {
    return guidance_.CalcPhaseEndFunction(phase_, nav);
  }
  /// Whether the last step found the current phase's gate crossed (braking
  /// and approach only; checked when the navigation source is not continuous).
  bool phase_end_reached() const { return phase_end_reached_; }
  bool engine_cut() const { return engine_cut_; }
  double engine_cutoff_time_s() const { return engine_cutoff_time_s_; }
  const NavEstimate& estimate() const { return estimate_; }
  const std::vector<RetargetResult>& diverts() const { return diverts_; }

 private:
  NavSource& nav_;
  DescentGuidance& guidance_;
  const TerrainSource& onboard_map_;
  MeasurementBus bus_;
  std::function<void(const NavEstimate&)> listener_;
  std::function<double()> mass_source_;
  FlightPhase phase_ = FlightPhase::kOrbit;
  NavEstimate estimate_;
  bool phase_end_reached_ = false;
  bool engine_cut_ = false;
  double engine_cutoff_time_s_;
  struct PendingDivert {
    double at_height_m;
    Eigen::Vector2d site_en_L;
  };
  std::optional<PendingDivert> pending_divert_;
  std::vector<RetargetResult> diverts_;
};

}  // namespace trnsim

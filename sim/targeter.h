#pragma once
// The targeter: solves the flight plan (de-orbit burn time and delta-V, braking
// duration) by shooting on the simulated trajectory, so that
//   - the post-burn periapsis lies at periapsis_altitude_m (below the PDI
//     altitude, so PDI happens at pdi_altitude_m on the way down),
//   - the braking guidance commands ignition_throttle at PDI (the Apollo
//     ignition criterion: PDI downrange distance), and
//   - the largest commanded throttle of the braking phase is peak_throttle
//     (the braking duration: as short as the engine allows with a margin).
//     This has two solutions: the efficient one that brakes hard from PDI
//     and peaks early, and a long one whose throttle first sags (the vehicle
//     speeds up while descending), peaks late and costs ~250 m/s more. The
//     targeter starts on the short (saturated) side, limits its steps in the
//     braking duration and accepts only points where the throttle does not
//     sag below 90 % of its PDI value before the peak, so it converges to the
//     efficient one,
// and then checks that the approach gate (position, velocity) is met.
//
// Method: damped Newton (Levenberg-Marquardt) on the scaled residuals with
// forward-difference Jacobians, step limits and backtracking. Each residual
// is a trajectory simulation to the approach gate; Ceres (installed) is not
// used because the problem is square and tiny (2-3 unknowns), each residual
// is an expensive, event-driven simulation that automatic differentiation
// cannot see through, and we need our own handling of failed trial
// trajectories (no PDI, missed gate) and of the step limits - a 60-line LM
// does all of that directly.
//
// and then checks that the braking throttle never exceeds max_braking_throttle.
//
// Optimizer mode (optimize_propellant): the free braking parameter, the
// ignition throttle (i.e. the PDI distance and, through the slope criterion,
// the braking duration), is chosen for the least propellant to the gate by a
// golden-section search over [optimize_min_ignition_throttle,
// optimize_max_throttle], each candidate re-solved by the targeter and
// rejected when its braking throttle exceeds optimize_max_throttle; the
// saving against the nominal is reported.

#include <functional>
#include <string>
#include <vector>

#include "core/config.h"
#include "sim/flight.h"

namespace trnsim {

struct TargetingConfig {
  double periapsis_altitude_m = 19000.0;
  bool solve_delta_v = true;
  double ignition_throttle = 0.95;
  double peak_throttle = 0.99;
  double max_braking_throttle = 1.0;
  int max_iterations = 40;
  double periapsis_tolerance_m = 5.0;
  double throttle_tolerance = 5e-4;
  double max_gate_position_error_m = 25.0;
  double max_gate_velocity_error_mps = 1.0;
  bool optimize_propellant = false;
  double optimize_max_throttle = 1.0;
  double optimize_min_ignition_throttle = 0.40;
  int optimize_iterations = 12;
  /// The braking-duration scan starts at this fraction of the guess and grows
  /// by scan_growth per step (a warm start, e.g. the polish on the full
  /// field, starts just below the previous solution).
  double scan_start_fraction = 0.7;
  double scan_growth = 1.08;
};

/// Reads `targeting:`; calls Finish().
TargetingConfig LoadTargetingConfig(const ConfigNode& node);

struct TargeterIteration {
  int iteration = 0;
  FlightPlan plan;
  std::vector<double> residuals;  ///< scaled
  double norm = 0.0;
  std::string note;
};

struct TargetingResult {
  bool success = false;
  std::string message;
  FlightPlan plan;
  std::vector<TargeterIteration> iterations;
  FlightResult gate_run;  ///< the run to the gate with the final plan
  double propellant_to_gate_kg = 0.0;
  int flights = 0;
  // Optimizer mode.
  bool optimized = false;
  FlightPlan nominal_plan;
  double nominal_propellant_to_gate_kg = 0.0;
  double optimized_ignition_throttle = 0.0;
  double optimized_peak_throttle = 0.0;
};

/// `sim` must be configured for targeting (stop_after = kBraking,
/// measure_periapsis = true, limit_propellant = false). `log` receives one
/// line per iteration. Never throws for unmeetable gates: success == false
/// and message says why.
TargetingResult SolveFlightPlan(FlightSimulator& sim, const TargetingConfig& config,
                                const FlightPlan& initial_guess,
                                const std::function<void(const std::string&)>& log);

/// A first guess from two-body orbit mechanics and the vehicle's acceleration.
FlightPlan CalcInitialGuess(const FlightSimulator& sim, const TargetingConfig& config,
                            const VehicleConfig& vehicle, double pdi_altitude_m, double gm,
                            double initial_phase_rad, double gate_range_m);

}  // namespace trnsim

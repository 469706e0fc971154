#pragma once
// Flight phases of the descent (DESIGN.md's phase sequence), with string
// round-trips so that logs, CSV and JSON agree.

#include <string>
#include <string_view>

namespace trnsim {

enum class FlightPhase {
  kOrbit,            ///< coasting in the initial circular orbit
  kDeorbitBurn,      ///< finite de-orbit burn (an impulsive burn has no duration)
  kDescentCoast,     ///< coasting from the de-orbit burn to PDI
  kBraking,          ///< powered descent initiation to the approach gate
  kApproach,         ///< pitch-up and throttle-down to the point above the site
  kVerticalDescent,  ///< constant-deceleration vertical descent
  kLanded,           ///< terminal
};

/// "orbit", "deorbit_burn", "descent_coast", "braking", "approach",
/// "vertical_descent", "landed".
std::string FlightPhaseToString(FlightPhase phase);
/// Inverse of FlightPhaseToString; throws std::invalid_argument on an unknown name.
FlightPhase StringToFlightPhase(std::string_view name);
/// Whether the main engine may fire in this phase.
bool IsPoweredPhase(FlightPhase phase);

}  // namespace trnsim

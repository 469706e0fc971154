#include "guidance/phase.h"

#include <array>
#include <stdexcept>
#include <utility>

namespace trnsim {
namespace {
constexpr std::array<std::pair<FlightPhase, const char*>, 7> kNames{{
    {FlightPhase::kOrbit, "orbit"},
    {FlightPhase::kDeorbitBurn, "deorbit_burn"},
    {FlightPhase::kDescentCoast, "descent_coast"},
    {FlightPhase::kBraking, "braking"},
    {FlightPhase::kApproach, "approach"},
    {FlightPhase::kVerticalDescent, "vertical_descent"},
    {FlightPhase::kLanded, "landed"},
}};
}  // namespace

std::string FlightPhaseToString(FlightPhase phase) {
  for (const auto& [p, n] : kNames) {
    if (p == phase) return n;
  }
  return "unknown";
}

FlightPhase StringToFlightPhase(std::string_view name) {
  for (const auto& [p, n] : kNames) {
    if (name == n) return p;
  }
  throw std::invalid_argument("unknown flight phase '" + std::string(name) + "'");
}

bool IsPoweredPhase(FlightPhase phase) {
  return phase == FlightPhase::kDeorbitBurn || phase == FlightPhase::kBraking ||
         phase == FlightPhase::kApproach || phase == FlightPhase::kVerticalDescent;
}

}  // namespace trnsim

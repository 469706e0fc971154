#pragma once
// The scenario runner: builds the world (gravity, terrain stack, sensors),
// targets the flight plan, flies it and writes the run directory:
//   config.resolved.yaml, trajectory.csv, events.json, summary.json,
//   sensors/<name>.csv, terrain_map.csv, run.log
// (plots/ are drawn by the caller, apps/report.h). Every file is written under
// a ".partial" name and renamed when complete.
//
// Exit semantics (apps/cmd_run.cpp): a flight that does not land is a result,
// not an error: summary.json says why (outcome crashed, out_of_propellant,
// no_pdi, gate_missed, timeout) and the command exits 0. Gates the targeter
// cannot meet are bad input: summary.json gets outcome targeting_failed and
// RunScenario throws a ConfigError naming the `targeting` key (exit 2).

#include <filesystem>
#include <string>

#include "sim/flight.h"
#include "sim/scenario.h"
#include "sim/targeter.h"

namespace trnsim {

struct RunOptions {
  /// Log a progress line about every this many wall seconds (0: never).
  double progress_period_s = 2.0;
};

struct RunSummary {
  FlightResult flight;
  TargetingResult targeting;
  double wall_time_s = 0.0;
  double targeting_wall_time_s = 0.0;
  double flight_wall_time_s = 0.0;
};

/// Runs the scenario into out_dir (created). Throws ConfigError/DataError for
/// bad input (including unmeetable gates, after writing summary.json).
RunSummary RunScenario(const ScenarioConfig& scenario, const std::filesystem::path& out_dir,
                       const RunOptions& options = {});

}  // namespace trnsim

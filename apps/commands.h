#pragma once
// The trnsim subcommands. Each lives in its own cmd_*.cpp and registers itself
// on the command line (apps/cli.h, a facade that keeps CLI11 out of the
// commands); its callback throws ConfigError/DataError for bad input, which
// main() turns into one line on stderr and exit code 2.

#include <stdexcept>

#include "apps/cli.h"

namespace trnsim::apps {

void AddGravityCommand(CliCommand& app);
void AddTerrainCommand(CliCommand& app);
void AddRunCommand(CliCommand& app);
void AddReportCommand(CliCommand& app);
void AddLidarCommand(CliCommand& app);
void AddRenderCommand(CliCommand& app);
void AddMcCommand(CliCommand& app);
void AddTrnCommand(CliCommand& app);
void AddHdaCommand(CliCommand& app);

/// Thrown by a command for a usage error found after parsing (exit code 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace trnsim::apps

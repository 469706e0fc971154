#pragma once
// The trnsim subcommands. Each lives in its own cmd_*.cpp and registers itself
// on the CLI11 app; its callback throws ConfigError/DataError for bad input,
// which main() turns into one line on stderr and exit code 2.

#include <CLI/CLI.hpp>

namespace trnsim::apps {

void AddGravityCommand(CLI::App& app);
void AddTerrainCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddReportCommand(CLI::App& app);
void AddLidarCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddMcCommand(CLI::App& app);

/// Thrown by a command for a usage error found after parsing (exit code 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace trnsim::apps

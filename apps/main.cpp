// trnsim: the command line. Exit codes: 0 success, 2 bad input (one line on
// stderr naming the file, key or line), 1 internal failure.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "apps/commands.h"
#include "core/errors.h"
#include "core/log.h"

int main(int argc, char** argv) {
  CLI::App app{"trnsim: lunar descent and landing simulation with a sensor perception chain"};
  app.require_subcommand(0, 1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level,
                 "Console log level (trace, debug, info, warn, error, off)")
      ->capture_default_str();
  app.parse_complete_callback([&] { trnsim::InitLogging(log_level); });

  trnsim::apps::CliCommand commands(&app);
  trnsim::apps::AddGravityCommand(commands);
  trnsim::apps::AddTerrainCommand(commands);
  trnsim::apps::AddRunCommand(commands);
  trnsim::apps::AddReportCommand(commands);
  trnsim::apps::AddLidarCommand(commands);
  trnsim::apps::AddRenderCommand(commands);
  trnsim::apps::AddMcCommand(commands);
  trnsim::apps::AddTrnCommand(commands);
  trnsim::apps::AddHdaCommand(commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "trnsim: %s (see --help)\n", e.what());
    return 2;
  } catch (const trnsim::ConfigError& e) {
    std::fprintf(stderr, "trnsim: %s\n", e.what());
    return 2;
  } catch (const trnsim::DataError& e) {
    std::fprintf(stderr, "trnsim: %s\n", e.what());
    return 2;
  } catch (const trnsim::apps::UsageError& e) {
    std::fprintf(stderr, "trnsim: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the system refuses (a name too long, no permission): bad input.
    std::fprintf(stderr, "trnsim: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trnsim: error: %s\n", e.what());
    return 1;
  }
  if (argc == 1) {
    std::fputs(app.help().c_str(), stdout);
  }
  return 0;
}

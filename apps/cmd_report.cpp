// trnsim report DIR: PNG plots of a run directory into DIR/plots/.
// A missing trajectory.csv or a malformed input is a DataError (exit 2); a
// missing python/matplotlib is a ReportError, which main() reports with exit 1.

#include <filesystem>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "apps/report.h"

namespace trnsim::apps {

void AddReportCommand(CliCommand& app) {
  CliCommand* cmd = app.add_subcommand(
      "report",
      "Plot a run directory into DIR/plots/: altitude, altimeter, velocimeter, topographic map");
  auto dir = std::make_shared<std::string>();
  cmd->add_option("DIR", *dir, "Run directory (holds trajectory.csv)")->required();
  cmd->callback([dir] { WriteReport(*dir); });
}

}  // namespace trnsim::apps

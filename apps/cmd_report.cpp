#include "apps/commands.h"

namespace trnsim::apps {
// Placeholder registration until its issue lands (replaced, never shipped).
void AddReportCommand(CLI::App& app) { app.add_subcommand("report", "(not built yet)"); }
}  // namespace trnsim::apps

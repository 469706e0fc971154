#include "apps/commands.h"

namespace trnsim::apps {
// Placeholder registration until its issue lands (replaced, never shipped).
void AddLidarCommand(CLI::App& app) { app.add_subcommand("lidar", "(not built yet)"); }
}  // namespace trnsim::apps

#include "apps/commands.h"

namespace trnsim::apps {
// Placeholder registration until its issue lands (replaced, never shipped).
void AddTerrainCommand(CLI::App& app) { app.add_subcommand("terrain", "(not built yet)"); }
}  // namespace trnsim::apps

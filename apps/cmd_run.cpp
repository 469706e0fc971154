#include "apps/commands.h"

namespace trnsim::apps {
// Placeholder registration until its issue lands (replaced, never shipped).
void AddRunCommand(CLI::App& app) { app.add_subcommand("run", "(not built yet)"); }
}  // namespace trnsim::apps

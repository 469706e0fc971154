#include "apps/commands.h"

namespace trnsim::apps {
// Placeholder registration until its issue lands (replaced, never shipped).
void AddGravityCommand(CLI::App& app) { app.add_subcommand("gravity", "(not built yet)"); }
}  // namespace trnsim::apps

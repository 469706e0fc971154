#include "apps/commands.h"

namespace trnsim::apps {
// Placeholder registration until its issue lands (replaced, never shipped).
void AddRenderCommand(CLI::App& app) { app.add_subcommand("render", "(not built yet)"); }
}  // namespace trnsim::apps

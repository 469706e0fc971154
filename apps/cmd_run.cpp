// trnsim run [SCENARIO.yaml] [--out DIR] [--no-plots]: targets and flies a
// descent and writes the run directory (sim/run.h), then draws the plots
// (apps/report.h). Without a scenario it flies the embedded nominal LSAM
// scenario into ./run-nominal/.
//
// Exit codes: 0 when the run completed, whatever its outcome (summary.json's
// `outcome` says landed, crashed, out_of_propellant, ...); 2 for bad input
// (a scenario, vehicle or data error, or gates the targeter cannot meet:
// summary.json then says targeting_failed); 1 for an internal failure.

#include <memory>
#include <string>

#include "apps/commands.h"
#include "apps/report.h"
#include "core/log.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace trnsim::apps {

void AddRunCommand(CliCommand& app) {
  struct Options {
    std::string scenario;
    std::string out;
    bool no_plots = false;
    double progress_s = 2.0;
  };
  auto opt = std::make_shared<Options>();
  CliCommand* cmd = app.add_subcommand(
      "run",
      "Target and fly a descent (no scenario: the embedded nominal LSAM into ./run-nominal/)");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML (data/scenarios/*.yaml)");
  cmd->add_option("--out", opt->out,
                  "Run directory (default ./run-nominal/ or ./run-<scenario name>/)");
  cmd->add_flag("--no-plots", opt->no_plots, "Skip the PNG plots");
  cmd->add_option("--progress-s", opt->progress_s, "Wall seconds between progress lines (0: none)")
      ->capture_default_str();
  cmd->callback([opt] {
    const ScenarioConfig sc =
        opt->scenario.empty() ? LoadEmbeddedNominalScenario() : LoadScenarioFile(opt->scenario);
    std::filesystem::path out = opt->out;
    if (out.empty()) out = opt->scenario.empty() ? "run-nominal" : "run-" + sc.name;
    RunOptions ro;
    ro.progress_period_s = opt->progress_s;
    const RunSummary s = RunScenario(sc, out, ro);
    if (!opt->no_plots) {
      WriteReport(out);
      spdlog::info("plots written to {}", (out / "plots").string());
    }
    spdlog::info("run directory {}: outcome {}", out.string(), OutcomeToString(s.flight.outcome));
  });
}

}  // namespace trnsim::apps

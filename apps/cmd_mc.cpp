// trnsim mc SCENARIO.yaml --runs N --out DIR [--threads T] [--shard k/K]:
// a Monte Carlo campaign of the scenario's dispersions (sim/dispersion.h,
// sim/montecarlo/campaign.h); under `mpirun -n R` every rank flies its share
// and rank 0 aggregates. `trnsim mc merge DIR [SHARD_DIR...]` aggregates the
// shards of a campaign. `trnsim mc-worker` (hidden) flies one run for them.
//
// Exit codes: 0 when every run of the share was flown (whatever the
// outcomes), 2 for bad input (scenario, dispersions, a missing run at merge),
// 1 for an internal failure.

#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <climits>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "apps/report.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/output.h"
#include "sim/montecarlo/campaign.h"
#include "sim/montecarlo/mpi.h"

namespace trnsim::apps {

namespace {

std::filesystem::path SelfExecutable() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) throw std::runtime_error("cannot find the trnsim executable (/proc/self/exe)");
  buf[n] = '\0';
  return buf;
}

void ParseShard(const std::string& text, int* index, int* count) {
  int k = 0, n = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d/%d%c", &k, &n, &tail) != 2 || n < 1 || k < 1 || k > n) {
    throw UsageError("--shard expects k/K with 1 <= k <= K, got '" + text + "'");
  }
  *index = k - 1;
  *count = n;
}

void Aggregate(const std::filesystem::path& dir, bool plots) {
  AggregateCampaign(dir);
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "mc_summary.json"));
  const auto& err = s["landing_error"]["position_error_m"];
  spdlog::info("mc: {} runs, {} landed; landing error mean {} m, p99 {} m; {}", s["runs"].dump(),
               s["landed"].dump(), err["mean"].dump(), err["p99"].dump(),
               (dir / "mc_summary.json").string());
  if (plots) WriteCampaignPlots(dir);
}

}  // namespace

void AddMcCommand(CliCommand& app) {
  struct Options {
    std::string scenario;
    int runs = 0;
    std::string out;
    int threads = 1;
    std::string shard;
    bool no_plots = false;
    bool no_progress = false;
    std::string merge_dir;
    std::vector<std::string> merge_from;
    bool merge_no_plots = false;
    std::string worker_scenario;
    int worker_run = -1;
    std::string worker_out;
  };
  auto opt = std::make_shared<Options>();
  CliCommand* cmd = app.add_subcommand(
      "mc", "Monte Carlo campaign of a scenario's dispersions (threads, shards, mpirun)");
  cmd->require_subcommand(0, 1);
  cmd->add_option("scenario", opt->scenario, "Scenario YAML with a dispersions: block");
  cmd->add_option("--runs", opt->runs, "Number of runs N (run i: RNG streams (seed, i))");
  cmd->add_option("--out", opt->out, "Campaign folder (resumed when it exists)");
  cmd->add_option("--threads", opt->threads, "Runs flown at once by this process")
      ->capture_default_str();
  cmd->add_option("--shard", opt->shard, "Fly only shard k of K (runs i with i mod K = k-1)");
  cmd->add_flag("--no-plots", opt->no_plots, "Skip the campaign's PNG plots");
  cmd->add_flag("--no-progress", opt->no_progress, "No progress bar on stderr");

  CliCommand* merge = cmd->add_subcommand(
      "merge",
      "Aggregate a campaign folder (after its shards), optionally gathering shard folders");
  merge->add_option("dir", opt->merge_dir, "Campaign folder")->required();
  merge->add_option("from", opt->merge_from,
                    "Other folders of the same campaign whose runs are moved in first");
  merge->add_flag("--no-plots", opt->merge_no_plots, "Skip the PNG plots");
  merge->callback([opt] {
    std::vector<std::filesystem::path> from(opt->merge_from.begin(), opt->merge_from.end());
    if (!std::filesystem::exists(std::filesystem::path(opt->merge_dir) / "campaign.json")) {
      throw DataError(opt->merge_dir, "no campaign.json here (expected a trnsim mc folder)");
    }
    if (!from.empty()) GatherShardRuns(opt->merge_dir, from);
    Aggregate(opt->merge_dir, !opt->merge_no_plots);
  });

  cmd->callback([opt, merge] {
    if (merge->parsed()) return;
    if (opt->scenario.empty()) throw UsageError("mc: expected SCENARIO.yaml (or mc merge DIR)");
    if (opt->runs < 1) throw UsageError("mc: --runs N (N >= 1) is required");
    if (opt->out.empty()) throw UsageError("mc: --out DIR is required");
    if (opt->threads < 1) throw UsageError("mc: --threads must be >= 1");
    CampaignOptions co;
    co.scenario = opt->scenario;
    co.runs = opt->runs;
    co.out = opt->out;
    co.threads = opt->threads;
    if (!opt->shard.empty()) ParseShard(opt->shard, &co.shard_index, &co.shard_count);
    co.worker = SelfExecutable();
    if (!MpiBuilt() && MpiLauncherSize() > 1) {
      throw UsageError(
          "mc: started by mpirun, but this trnsim was built without MPI (install libopenmpi-dev "
          "and configure again), so every rank would fly every run; use --threads or --shard");
    }
    MpiWorld world = MpiStart(nullptr, nullptr);
    co.rank = world.rank;
    co.ranks = world.size;
    co.progress = !opt->no_progress && world.rank == 0;
    try {
      if (world.size > 1 && world.rank == 0) {
        spdlog::info("mc: {} MPI ranks, {} threads each", world.size, co.threads);
      }
      const CampaignShareResult r = RunCampaignShare(co);
      const long flown = MpiSum(world, r.flown);
      const long failed = MpiSum(world, r.failed);
      const long skipped = MpiSum(world, r.skipped);
      MpiBarrier(world);
      if (world.rank == 0) {
        spdlog::info("mc: flew {} runs ({} not landed), {} already complete", flown, failed,
                     skipped);
        const std::vector<int> missing = FindMissingRuns(co.out);
        if (missing.empty()) {
          Aggregate(co.out, !opt->no_plots);
        } else {
          spdlog::info(
              "mc: shard {}/{} done; {} runs of the campaign remain: run the other shards, then "
              "`trnsim mc merge {}`",
              co.shard_index + 1, co.shard_count, missing.size(), co.out.string());
        }
      }
      MpiBarrier(world);
      MpiStop(&world);
    } catch (const std::exception& e) {
      if (world.size > 1) {
        std::fprintf(stderr, "trnsim: rank %d: %s\n", world.rank, e.what());
        const bool bad_input = dynamic_cast<const ConfigError*>(&e) != nullptr ||
                               dynamic_cast<const DataError*>(&e) != nullptr;
        MpiAbortAll(world, bad_input ? 2 : 1);
      }
      MpiStop(&world);
      throw;
    }
  });

  CliCommand* worker = app.add_subcommand("mc-worker", "Fly one run of a campaign (used by mc)");
  worker->group("");  // hidden
  worker->add_option("scenario", opt->worker_scenario)->required();
  worker->add_option("--run", opt->worker_run)->required();
  worker->add_option("--out", opt->worker_out)->required();
  worker->callback(
      [opt] { RunCampaignWorker(opt->worker_scenario, opt->worker_run, opt->worker_out); });
}

}  // namespace trnsim::apps

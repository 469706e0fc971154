#pragma once
// Monte Carlo campaigns: N dispersed runs of one scenario (sim/dispersion.h)
// into DIR/runs/run_NNNNN/, then the campaign's aggregate:
//
//   DIR/campaign.json   the campaign (scenario, seed, run count, dispersed keys)
//   DIR/runs/run_NNNNN/ a normal run folder (sim/run.h) plus dispersions.json
//                       (the drawn values) and worker.log (the run's console)
//   DIR/runs.csv        one row per run
//   DIR/mc_summary.json outcomes, landing error statistics and 3-sigma ellipse,
//                       propellant margin, touchdown velocities, NEES
//
// Every run is flown by a child process (`trnsim mc-worker`), so runs share
// no state (logging, caches) whatever the number of threads; a pool of
// `threads` threads keeps that many children busy, each run single-threaded
// (TRNSIM_THREADS=1, core/threads.h). A run is written into
// run_NNNNN.partial/ and renamed when complete; a campaign started again on
// the same DIR skips the complete runs and redoes the partial ones, so a
// killed campaign resumes to the same results. A shard k/K takes the runs
// i with i mod K = k - 1; an MPI rank r of R takes every R-th run of its
// shard's list from the r-th.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace trnsim {

struct CampaignOptions {
  std::filesystem::path scenario;
  int runs = 0;
  std::filesystem::path out;
  int threads = 1;
  int shard_index = 0;  ///< 0-based
  int shard_count = 1;
  bool progress = true;          ///< the progress bar on stderr
  std::filesystem::path worker;  ///< the trnsim executable that flies one run
  int rank = 0;                  ///< MPI rank and size
  int ranks = 1;
};

struct CampaignShareResult {
  int runs_here = 0;  ///< runs of this process' share
  int skipped = 0;    ///< already complete
  int flown = 0;
  int failed = 0;  ///< flown runs whose outcome is not `landed`
};

/// "run_00042".
std::string CampaignRunName(int index);

/// Validates the scenario and its dispersions (run 0 is drawn and loaded),
/// writes DIR/campaign.json (or checks that DIR holds the same campaign) and
/// flies this process' share of the runs that are not complete. Throws
/// ConfigError for bad input, including a run whose dispersed scenario the
/// loaders reject.
CampaignShareResult RunCampaignShare(const CampaignOptions& options);

/// The indices of the runs missing from DIR/runs (empty: complete).
std::vector<int> FindMissingRuns(const std::filesystem::path& dir);

/// Moves the complete runs of other campaign folders of the same campaign
/// into `dir` (shards run on machines without a shared disk).
void GatherShardRuns(const std::filesystem::path& dir,
                     const std::vector<std::filesystem::path>& from);

/// Writes DIR/runs.csv and DIR/mc_summary.json from the run folders. Throws
/// DataError naming the missing runs when the campaign is not complete.
void AggregateCampaign(const std::filesystem::path& dir);

/// The body of `trnsim mc-worker`: run `run_index` of the campaign of
/// `scenario` into out_dir (dispersions.json, then the run folder).
void RunCampaignWorker(const std::filesystem::path& scenario, int run_index,
                       const std::filesystem::path& out_dir);

}  // namespace trnsim

#pragma once
// The run report: PNG plots of one run directory (the reference's Figures 3,
// 4, 7, 8, 9), drawn by an embedded matplotlib script (apps/report_plots.py).
// Used by `trnsim report DIR` and at the end of `trnsim run`.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace trnsim::apps {

/// Python with numpy/matplotlib is missing or the plot script failed: an
/// environment problem, not bad input (the CLI exits 1).
class ReportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The interpreter used for plots: $TRNSIM_PLOT_PYTHON when set, else the
/// CMake cache value TRNSIM_PLOT_PYTHON (/usr/bin/python3 on Debian).
std::string PlotPython();

/// Writes RUN_DIR/plots/{altitude,altimeter,velocimeter_horizontal,
/// velocimeter_vertical,topo_map}.png. Throws DataError when RUN_DIR has no
/// trajectory.csv or an input file is malformed, ReportError when python or
/// matplotlib is missing or the script fails otherwise.
void WriteReport(const std::filesystem::path& run_dir);

/// Writes CAMPAIGN_DIR/plots/{landing_dispersion,landing_error,propellant,
/// touchdown_speeds,nees}.png from runs.csv and mc_summary.json (the embedded
/// apps/mc_plots.py). Throws like WriteReport.
void WriteCampaignPlots(const std::filesystem::path& campaign_dir);

}  // namespace trnsim::apps

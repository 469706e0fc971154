#pragma once
// The CSV inputs of the trnsim commands, parsed from text so that the parsers
// can be tested and fuzzed without files:
//  - `trnsim gravity --points IN.csv`: a header naming the columns
//    name,x_m,y_m,z_m,N (any order, extra columns ignored), one point per row;
//  - `trnsim render --scenario`: the run's trajectory.csv (columns t_s,
//    east_m, north_m, up_m among others).
// A malformed file is a DataError naming the path, the line and the column.

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace trnsim::apps {

struct GravityPointRow {
  std::string name;
  Eigen::Vector3d p_MQ_M = Eigen::Vector3d::Zero();
  int N = 0;     ///< degree and order to use for this row
  int line = 0;  ///< in the input file, for errors
};

/// Rows of a points file (at least the header; no rows is not an error).
std::vector<GravityPointRow> ParseGravityPointsCsv(std::string_view text,
                                                   const std::filesystem::path& path);

struct TrajectoryRow {
  double t_s = 0;
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();  ///< east, north, up [m] in L
};

/// Positions in L of a trajectory.csv; at least two rows, else a DataError.
std::vector<TrajectoryRow> ParseTrajectoryCsv(std::string_view text,
                                              const std::filesystem::path& path);

}  // namespace trnsim::apps

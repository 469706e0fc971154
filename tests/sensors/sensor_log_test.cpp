#include "sensors/sensor_log.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

TEST(SensorLog, AltimeterCsvIsWrittenOnCommitWithFullPrecision) {
  const auto dir = testing::MakeTempDir("alt_log");
  const auto path = dir / "sensors" / "altimeter.csv";
  {
    AltimeterLog log(path);
    AltimeterSample a;
    a.t = SimTime::FromMicroseconds(1200000);
    a.valid = true;
    a.truth_range_m = 0.1;
    a.measured_range_m = 1.0 / 3.0;
    a.truth_height_m = 19300.25;
    log.Append(a);
    AltimeterSample b;  // invalid, NaN measured
    b.t = SimTime::FromMicroseconds(1400000);
    b.truth_range_m = 25000.0;
    log.Append(b);
    EXPECT_FALSE(std::filesystem::exists(path));  // nothing final before Commit
    log.Commit();
    EXPECT_EQ(log.rows(), 2);
  }
  const auto lines = Lines(ReadTextFile(path));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "t_s,valid,truth_range_m,measured_range_m,truth_height_m");
  EXPECT_EQ(lines[1], "1.2,1,0.10000000000000001,0.33333333333333331,19300.25");
  EXPECT_EQ(lines[2], "1.3999999999999999,0,25000,nan,nan");
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
}

TEST(SensorLog, UncommittedLogLeavesNoFile) {
  const auto dir = testing::MakeTempDir("vel_log");
  const auto path = dir / "velocimeter.csv";
  {
    VelocimeterLog log(path);
    log.Append(VelocimeterSample{});
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
}

TEST(SensorLog, VelocimeterCsvColumns) {
  const auto dir = testing::MakeTempDir("vel_log2");
  const auto path = dir / "velocimeter.csv";
  VelocimeterLog log(path);
  VelocimeterSample s;
  s.t = SimTime::FromSeconds(2.0);
  s.valid = true;
  s.truth_enu_mps = Eigen::Vector3d(1, 2, -3);
  s.measured_enu_mps = Eigen::Vector3d(1.5, 2.5, -3.5);
  log.Append(s);
  log.Commit();
  const auto lines = Lines(ReadTextFile(path));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0],
            "t_s,valid,truth_e_mps,truth_n_mps,truth_u_mps,measured_e_mps,measured_n_mps,"
            "measured_u_mps");
  EXPECT_EQ(lines[1], "2,1,1,2,-3,1.5,2.5,-3.5");
}

}  // namespace
}  // namespace trnsim

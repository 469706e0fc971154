// Sensor faults (sim/faults.h): the scenario block, and what each fault does
// to the measurements.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/config.h"
#include "core/errors.h"
#include "env/moon.h"
#include "sim/faults.h"

namespace trnsim {
namespace {

FaultConfig Load(const std::string& yaml) {
  return LoadFaultConfig(ConfigNode::LoadString(yaml, "faults.yaml").Child("faults"));
}

std::string ErrorOf(const std::string& yaml) {
  try {
    Load(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kAll =
    "faults:\n"
    "  altimeter_dropout: {from_s: 100, to_s: 200}\n"
    "  trn_outliers: {from_s: 300, to_s: 320, offset_m: [500, 0, 0]}\n"
    "  velocimeter_bias_jump: {at_s: 400, bias_mps: [0.5, 0, 0], sensor: velocimeter}\n";

TEST(Faults, LoadAndFormat) {
  const FaultConfig f = Load(kAll);
  ASSERT_TRUE(f.altimeter_dropout && f.trn_outliers && f.velocimeter_bias_jump);
  EXPECT_EQ(f.altimeter_dropout->to_s, 200.0);
  EXPECT_EQ(f.velocimeter_bias_jump->sensor, "velocimeter");
  EXPECT_EQ(FormatFaultConfig(f),
            "faults: {altimeter_dropout: {from_s: 100, to_s: 200}, trn_outliers: {from_s: 300, "
            "to_s: 320, offset_m: [500, 0, 0]}, velocimeter_bias_jump: {at_s: 400, bias_mps: "
            "[0.5, 0, 0], sensor: velocimeter}}\n");
  // The formatted block reads back to the same.
  EXPECT_EQ(FormatFaultConfig(Load(FormatFaultConfig(f))), FormatFaultConfig(f));
  EXPECT_EQ(FormatFaultConfig(FaultConfig{}), "");
  EXPECT_NE(ErrorOf("faults: {altimeter_dropout: {from_s: 5, to_s: 1}}\n")
                .find("faults.altimeter_dropout.to_s"),
            std::string::npos);
  EXPECT_NE(ErrorOf("faults: {altimeter_dropout: {from_s: 5}}\n").find("to_s"), std::string::npos);
  EXPECT_NE(ErrorOf("faults: {lidar_dropout: {from_s: 1, to_s: 2}}\n").find("faults.lidar_dropout"),
            std::string::npos);
}

TEST(Faults, AltimeterDropoutInvalidatesInsideTheInterval) {
  const FaultConfig f = Load(kAll);
  AltimeterMeasurement a;
  a.sensor = "altimeter";
  a.valid = true;
  a.range_m = 1000.0;
  Measurement m = a;
  EXPECT_FALSE(ApplyFaults(f, 99.9, &m));
  EXPECT_TRUE(std::get<AltimeterMeasurement>(m).valid);
  EXPECT_FALSE(ApplyFaults(f, std::nan(""), &m));  // before PDI
  EXPECT_TRUE(ApplyFaults(f, 150.0, &m));
  EXPECT_FALSE(std::get<AltimeterMeasurement>(m).valid);
  EXPECT_TRUE(std::isnan(std::get<AltimeterMeasurement>(m).range_m));
}

TEST(Faults, TrnOutliersShiftTheFixEast) {
  const FaultConfig f = Load(kAll);
  const Ellipsoid& E = Ellipsoid::Moon();
  TrnFixMeasurement t;
  t.sensor = "nav_camera";
  t.valid = true;
  t.p_MS_M = E.CalcCartesian(Geodetic{0.0, 0.41, 2000.0});
  Measurement m = t;
  EXPECT_TRUE(ApplyFaults(f, 310.0, &m));
  const Eigen::Vector3d d = std::get<TrnFixMeasurement>(m).p_MS_M - t.p_MS_M;
  const Eigen::Vector3d d_enu = E.CalcRotationEnu(0.0, 0.41).transpose() * d;
  EXPECT_NEAR(d_enu.x(), 500.0, 1e-6);
  EXPECT_NEAR(d_enu.tail<2>().norm(), 0.0, 1e-6);
  Measurement later = t;
  EXPECT_FALSE(ApplyFaults(f, 321.0, &later));
}

TEST(Faults, VelocimeterBiasJumpStaysOn) {
  const FaultConfig f = Load(kAll);
  VelocimeterMeasurement v;
  v.sensor = "velocimeter";
  v.valid = true;
  v.v_enu_mps = Eigen::Vector3d(1, 2, 3);
  Measurement before = v, after = v;
  EXPECT_FALSE(ApplyFaults(f, 399.0, &before));
  EXPECT_TRUE(ApplyFaults(f, 4000.0, &after));
  EXPECT_EQ(std::get<VelocimeterMeasurement>(after).v_enu_mps, Eigen::Vector3d(1.5, 2, 3));
  v.sensor = "other_velocimeter";  // the fault names one sensor
  Measurement other = v;
  EXPECT_FALSE(ApplyFaults(f, 4000.0, &other));
}

}  // namespace
}  // namespace trnsim

#include "sim/vehicle.h"

#include <gtest/gtest.h>

#include "core/errors.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

VehicleConfig FromText(const std::string& text) {
  return LoadVehicleConfig(ConfigNode::LoadString(text, "vehicle.yaml"));
}

std::string ErrorOf(const std::string& text) {
  try {
    FromText(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kGood =
    "name: v\nmass_kg: 1000\npropellant_kg: 400\nmain_engine: {count: 2, thrust_n: 1000, isp_s: "
    "300}\n";

TEST(Vehicle, ShippedVehiclesHaveTheReferenceNumbers) {
  const VehicleConfig lsam = LoadVehicleFile(testing::SourceDir() / "data/vehicles/lsam.yaml");
  EXPECT_EQ(lsam.mass_kg, 42284.0);
  EXPECT_EQ(lsam.propellant_kg, 17399.0);
  EXPECT_EQ(lsam.main_engine.count, 4);
  EXPECT_EQ(lsam.max_thrust_n(), 4 * 66700.0);
  EXPECT_NEAR(lsam.mass_flow_kgps(lsam.max_thrust_n()), 266800.0 / (440.0 * 9.80665), 1e-12);
  EXPECT_NEAR(lsam.mass_flow_kgps(lsam.max_thrust_n()), 61.832, 1e-3);
  EXPECT_EQ(lsam.main_engine.throttle_min, 0.1);
  EXPECT_TRUE(lsam.has_rcs);
  EXPECT_EQ(lsam.rcs.count, 16);
  const VehicleConfig rob = LoadVehicleFile(testing::SourceDir() / "data/vehicles/robotic.yaml");
  EXPECT_EQ(rob.mass_kg, 5810.0);
  EXPECT_EQ(rob.propellant_kg, 4186.0);
  EXPECT_NEAR(rob.mass_flow_kgps(rob.max_thrust_n()), 4 * 5338.0 / (309.0 * 9.80665), 1e-12);
}

TEST(Vehicle, RejectsImpossibleVehicles) {
  EXPECT_EQ(FromText(kGood).dry_mass_kg(), 600.0);
  EXPECT_NE(ErrorOf("name: v\nmass_kg: -5\npropellant_kg: 1\nmain_engine: {count: 1, thrust_n: 1, "
                    "isp_s: 1}\n")
                .find("mass_kg"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: v\nmass_kg: 100\npropellant_kg: 150\nmain_engine: {count: 1, thrust_n: "
                    "1e6, isp_s: 300}\n")
                .find("propellant_kg"),
            std::string::npos);
  // 600 kg dry weighs 972 N on the Moon; 2 x 400 N cannot land it.
  const std::string low = ErrorOf(
      "name: v\nmass_kg: 1000\npropellant_kg: 400\nmain_engine: {count: 2, thrust_n: 400, isp_s: "
      "300}\n");
  EXPECT_NE(low.find("thrust-to-weight too low"), std::string::npos) << low;
  EXPECT_NE(ErrorOf("name: v\nmass_kg: 1000\npropellant_kg: 400\n").find("main_engine"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kGood) + "colour: red\n").find("unknown key"), std::string::npos);
  EXPECT_NE(
      ErrorOf("name: v\nmass_kg: 1000\npropellant_kg: 400\nmain_engine: {count: 2, thrust_n: 1000, "
              "isp_s: 300, throttle_min: 0.5, throttle_max: 0.4}\n")
          .find("throttle_min"),
      std::string::npos);
}

}  // namespace
}  // namespace trnsim

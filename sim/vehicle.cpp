#include "sim/vehicle.h"

#include <fmt/format.h>

namespace trnsim {
namespace {
EngineConfig LoadEngine(const ConfigNode& n, bool throttleable) {
  EngineConfig e;
  n.ReadRequired("count", &e.count);
  n.ReadRequired("thrust_n", &e.thrust_n);
  n.ReadRequired("isp_s", &e.isp_s);
  if (throttleable) {
    n.Read("throttle_min", &e.throttle_min);
    n.Read("throttle_max", &e.throttle_max);
  }
  n.CheckRange("count", e.count, 1, 1000);
  n.CheckPositive("thrust_n", e.thrust_n);
  n.CheckPositive("isp_s", e.isp_s);
  if (throttleable) {
    n.CheckRange("throttle_max", e.throttle_max, 0.0, 1.0, true, false);
    n.CheckRange("throttle_min", e.throttle_min, 0.0, e.throttle_max, true, false);
  }
  n.Finish();
  return e;
}
}  // namespace

VehicleConfig LoadVehicleConfig(const ConfigNode& node) {
  VehicleConfig v;
  node.ReadRequired("name", &v.name);
  node.ReadRequired("mass_kg", &v.mass_kg);
  node.ReadRequired("propellant_kg", &v.propellant_kg);
  node.Require("main_engine");
  if (!node.Child("main_engine").IsMap()) node.Fail("main_engine", "expected a mapping");
  if (v.mass_kg <= 0) node.Fail("mass_kg", fmt::format("mass must be positive, got {}", v.mass_kg));
  if (v.propellant_kg < 0) {
    node.Fail("propellant_kg", fmt::format("propellant must be >= 0, got {}", v.propellant_kg));
  }
  if (v.propellant_kg >= v.mass_kg) {
    node.Fail("propellant_kg",
              fmt::format("propellant ({} kg) must be less than the total mass ({} kg)",
                          v.propellant_kg, v.mass_kg));
  }
  v.main_engine = LoadEngine(node.Child("main_engine"), true);
  if (node.Has("rcs")) {
    v.has_rcs = true;
    v.rcs = LoadEngine(node.Child("rcs"), false);
  } else {
    node.MarkUsed("rcs");
  }
  v.hda = LoadHdaVehicleConfig(node);
  const double weight_n = v.dry_mass_kg() * kLunarSurfaceGravity_mps2;
  if (v.max_thrust_n() <= weight_n) {
    node.Fail(
        "main_engine",
        fmt::format("thrust-to-weight too low to land: full thrust {:.0f} N <= lunar weight at "
                    "touchdown {:.0f} N (dry mass {:.0f} kg x 1.62 m/s^2)",
                    v.max_thrust_n(), weight_n, v.dry_mass_kg()));
  }
  node.Finish();
  return v;
}

VehicleConfig LoadVehicleFile(const std::filesystem::path& path) {
  return LoadVehicleConfig(ConfigNode::LoadFile(path));
}

}  // namespace trnsim

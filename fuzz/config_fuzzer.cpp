// The YAML configuration layer: the text is parsed as a scenario root and
// handed to every loader (scenario with its vehicle, terrain stack, guidance
// and targeting; dispersions applied to run 1; each sensor and the camera).
// A scenario that loads must write a resolved config that loads again.
#include <filesystem>
#include <string>

#include "core/config.h"
#include "env/terrain_stack.h"
#include "fuzz/fuzz_util.h"
#include "sensors/altimeter.h"
#include "sensors/camera.h"
#include "sensors/doppler_lidar.h"
#include "sensors/flash_lidar.h"
#include "sensors/imu.h"
#include "sensors/laser_altimeter.h"
#include "sensors/velocimeter.h"
#include "sim/dispersion.h"
#include "sim/scenario.h"
#include "sim/vehicle.h"

namespace {
// Relative paths in the seeds (../vehicles/lsam.yaml) resolve as in data/scenarios.
const std::filesystem::path kBase = std::filesystem::path(TRNSIM_SOURCE_DIR) / "data/scenarios";

trnsim::ConfigNode Parse(const std::string& text) {
  return trnsim::ConfigNode::LoadString(text, "fuzz.yaml", kBase);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::QuietLogs();
  const std::string text(fuzz::AsText(data, size));
  fuzz::ExpectOnlyTypedErrors([&] {
    const ConfigNode root = Parse(text);
    const ScenarioConfig s = LoadScenario(root);
    const ScenarioConfig again = LoadScenario(Parse(FormatResolvedScenario(s)));
    TRNSIM_DEMAND(FormatResolvedScenario(again) == FormatResolvedScenario(s));
  });
  fuzz::ExpectOnlyTypedErrors([&] {
    const ConfigNode root = Parse(text);
    const auto dispersions = LoadDispersions(root);
    (void)LoadScenario(ApplyDispersions(root, dispersions, 1));
  });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadVehicleConfig(Parse(text)); });
  fuzz::ExpectOnlyTypedErrors([&] {
    const ConfigNode root = Parse(text);
    (void)LoadTerrainStackConfig(root.Has("terrain") ? root.Child("terrain") : root);
  });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadAltimeterConfig(Parse(text)); });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadVelocimeterConfig(Parse(text)); });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadImuConfig(Parse(text)); });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadLaserAltimeterConfig(Parse(text)); });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadFlashLidarConfig(Parse(text)); });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadDopplerLidarConfig(Parse(text)); });
  fuzz::ExpectOnlyTypedErrors([&] { (void)LoadCameraConfig(Parse(text)); });
  return 0;
}

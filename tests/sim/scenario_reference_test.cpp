// The optional `reference:` block of a scenario, and summary.json's comparison.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/config.h"
#include "core/errors.h"
#include "core/output.h"
#include "sim/scenario.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

ScenarioConfig LoadShippedWith(const std::string& file, const std::string& extra) {
  const std::filesystem::path dir = testing::SourceDir() / "data/scenarios";
  std::string text = ReadTextFile(dir / file);
  text += extra;
  return LoadScenario(ConfigNode::LoadString(text, file, dir));
}

TEST(ScenarioReference, ShippedLsamScenariosCarryTheLsamReference) {
  for (const char* file : {"nominal_lsam.yaml", "nominal_lsam_sensors.yaml"}) {
    const ScenarioConfig s = LoadShippedWith(file, "");
    ASSERT_TRUE(s.reference.has_value()) << file;
    EXPECT_EQ(s.reference->landed_mass_kg, 27155.0) << file;  // REFERENCE.md
    EXPECT_EQ(s.reference->descent_propellant_kg, 15129.0) << file;
  }
  EXPECT_TRUE(LoadEmbeddedNominalScenario().reference.has_value());
}

TEST(ScenarioReference, RoboticScenarioHasNone) {
  EXPECT_FALSE(LoadShippedWith("nominal_robotic.yaml", "").reference.has_value());
}

TEST(ScenarioReference, BadReferenceNamesTheKey) {
  try {
    (void)LoadShippedWith("nominal_robotic.yaml", "reference: {landed_mass: 100}\n");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "reference.landed_mass");
  }
  try {
    (void)LoadShippedWith("nominal_robotic.yaml", "reference: {landed_mass_kg: -1}\n");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "reference.landed_mass_kg");
  }
}

// A path the system refuses (here a file name longer than NAME_MAX) is a
// missing file naming the key, not a filesystem_error escaping the reader
// (found by fuzz_config; the input is in fuzz/corpus/config).
TEST(ScenarioReference, UnusablePathsAreMissingFilesNamingTheKey) {
  const std::string long_name(300, 'x');
  const std::string nominal =
      ReadTextFile(testing::SourceDir() / "data/scenarios/nominal_lsam.yaml");
  for (const auto& [from, to, key] :
       {std::tuple<std::string, std::string, std::string>{"../vehicles/lsam.yaml",
                                                          long_name + ".yaml", "vehicle"},
        {"gravity: {model: builtin}", "gravity: {model: " + long_name + ".cof}",
         "gravity.model"}}) {
    std::string text = nominal;
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    try {
      (void)LoadScenario(
          ConfigNode::LoadString(text, "s.yaml", testing::SourceDir() / "data/scenarios"));
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key);
      EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(PathExists(std::filesystem::path("/tmp") / long_name));
  EXPECT_TRUE(PathExists(testing::SourceDir() / "data/scenarios/nominal_lsam.yaml"));
}

TEST(ScenarioReference, ResolvedConfigKeepsTheReferenceAndFullProceduralSettings) {
  const ScenarioConfig s = LoadShippedWith("nominal_lsam.yaml", "");
  const std::string text = FormatResolvedScenario(s);
  EXPECT_NE(text.find("reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}"),
            std::string::npos)
      << text;
  // The resolved text loads back into the same terrain settings.
  const ScenarioConfig r = LoadScenario(ConfigNode::LoadString(text, "resolved.yaml", "/"));
  ASSERT_EQ(r.terrain.layers.size(), 2u);  // the 30 m layer and the world's detail
  const ProceduralTerrainConfig& p = s.terrain.layers[0].procedural;
  const ProceduralTerrainConfig& q = r.terrain.layers[0].procedural;
  EXPECT_EQ(q.roughness.rms_m, p.roughness.rms_m);
  EXPECT_EQ(q.roughness.reference_scale_m, p.roughness.reference_scale_m);
  EXPECT_EQ(q.craters.d_max_m, p.craters.d_max_m);
  EXPECT_EQ(q.rocks.k, p.rocks.k);
  EXPECT_EQ(q.site_lat_rad, p.site_lat_rad);
  EXPECT_EQ(q.site_lon_rad, p.site_lon_rad);
  EXPECT_EQ(r.site_lon_rad, s.site_lon_rad);
  EXPECT_EQ(r.orbit.initial_phase_rad, s.orbit.initial_phase_rad);
  EXPECT_EQ(r.guidance.approach.azimuth_rad, s.guidance.approach.azimuth_rad);
  EXPECT_EQ(r.terrain.layers[0].options.mode, s.terrain.layers[0].options.mode);
  EXPECT_TRUE(r.reference.has_value());
}

TEST(ScenarioReference, ResolvedConfigKeepsADetailLayerAndABicubicProceduralLayer) {
  // The shipped nominal world (data/terrain/world_nominal.yaml's layers), with
  // the detail's settings changed to values no default has.
  std::string text = ReadTextFile(testing::SourceDir() / "data/scenarios/nominal_lsam.yaml");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"center_m: [-250000, 0]", "center_m: [-9000, 0]"},
           {"finest_m: 0.1", "finest_m: 0.2"},
           {"seed: 20261216", "seed: 9"},
           {"craters: {d_max_m: 120}", "craters: {d_max_m: 90}"},
           {"roughness: {rms_m: 0.15,", "roughness: {rms_m: 0.2,"}}) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  const ScenarioConfig s =
      LoadScenario(ConfigNode::LoadString(text, "s.yaml", testing::SourceDir() / "data/scenarios"));
  ASSERT_EQ(s.terrain.layers.size(), 2u);
  EXPECT_EQ(s.terrain.layers[0].procedural_interpolation, Interpolation::kBicubic);
  const WorldDetailConfig& d = s.terrain.layers[1].detail;
  EXPECT_EQ(d.site_lon_rad, s.site_lon_rad);  // the scenario's site
  const std::string resolved = FormatResolvedScenario(s);
  const ScenarioConfig r = LoadScenario(ConfigNode::LoadString(resolved, "resolved.yaml", "/"));
  const std::string again = FormatResolvedScenario(r);  // the same but its first line (the file)
  EXPECT_EQ(again.substr(again.find('\n')), resolved.substr(resolved.find('\n')));
  ASSERT_EQ(r.terrain.layers.size(), 2u);
  EXPECT_EQ(r.terrain.layers[0].procedural_interpolation, Interpolation::kBicubic);
  const WorldDetailConfig& e = r.terrain.layers[1].detail;
  EXPECT_EQ(e.center_east_m, -9000.0);
  EXPECT_EQ(e.finest_m, 0.2);
  EXPECT_EQ(e.seed, 9u);
  EXPECT_EQ(e.craters.d_max_m, 90.0);
  EXPECT_EQ(e.roughness.rms_m, 0.2);
  EXPECT_EQ(r.terrain.layers[1].options.blend_margin_m, s.terrain.layers[1].options.blend_margin_m);
}

}  // namespace
}  // namespace trnsim

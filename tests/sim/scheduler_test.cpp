// The scheduler's clocks, the measurement bus, the scenario's flight-software
// blocks, the onboard map, and the boundary between flight software and truth.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "core/errors.h"
#include "env/onboard_map.h"
#include "sim/measurement_bus.h"
#include "sim/scenario.h"
#include "sim/scheduler.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

TEST(TickSchedule, NextMultipleIsStrictlyAfterForAnySign) {
  EXPECT_EQ(NextMultiple(0, 10), 10);
  EXPECT_EQ(NextMultiple(9, 10), 10);
  EXPECT_EQ(NextMultiple(10, 10), 20);
  EXPECT_EQ(NextMultiple(-5, 10), 0);
  EXPECT_EQ(NextMultiple(-10, 10), 0);
  EXPECT_EQ(NextMultiple(-11, 10), -10);
}

TEST(TickSchedule, CoprimeClocksMergeInTimeOrder) {
  // 3 Hz and 7 Hz (periods 333333 and 142857 us) and a 10 Hz step.
  TickSchedule s({100000, 333333, 142857});
  s.Restart(0.0);
  const std::vector<bool> all(3, true);
  std::vector<int> count(3, 0);
  int64_t last = 0;
  int both = 0;
  while (true) {
    const int64_t tick = s.NextTick(all, std::numeric_limits<int64_t>::max());
    if (tick > 10'000'000) break;
    ASSERT_GT(tick, last);
    last = tick;
    const std::vector<size_t> due = s.TakeDue(tick);
    ASSERT_FALSE(due.empty());
    if (due.size() > 1) ++both;
    for (size_t i : due) ++count[i];
  }
  EXPECT_EQ(count[0], 100);  // 0.1 .. 10.0 s
  EXPECT_EQ(count[1], 30);   // 10 s / 333333 us
  EXPECT_EQ(count[2], 70);   // 10 s / 142857 us
  EXPECT_EQ(both, 10);       // 333333 and 142857 us meet every 999999 us
}

TEST(TickSchedule, InactiveClocksDoNotStopButStillAdvance) {
  TickSchedule s({100000, 30000});
  s.Restart(0.0);
  const std::vector<bool> only_first{true, false};
  EXPECT_EQ(s.NextTick(only_first, std::numeric_limits<int64_t>::max()), 100000);
  // At 100000 us nothing of the second clock is due (its tick is 30000).
  EXPECT_EQ(s.TakeDue(100000), (std::vector<size_t>{0}));
  EXPECT_EQ(s.next_us(1), 30000);
}

TEST(TickSchedule, RestartAtAPhaseBoundaryBetweenMicroseconds) {
  TickSchedule s({100000});
  // A phase that starts 0.3 us before a tick keeps that tick (rounding the
  // start to the nearest microsecond would skip it).
  s.Restart(0.1 - 0.3e-6);
  EXPECT_EQ(s.next_us(0), 100000);
  // A phase that starts exactly on a tick gets the next one.
  s.Restart(0.1);
  EXPECT_EQ(s.next_us(0), 200000);
  s.Restart(0.1 + 0.3e-6);
  EXPECT_EQ(s.next_us(0), 200000);
}

TEST(MeasurementBus, DeliversUpToTheStepInOrderToEverySubscriber) {
  MeasurementBus bus;
  std::vector<int64_t> a, b;
  bus.Subscribe([&](const Measurement& m) { a.push_back(HeaderOf(m).t.us()); });
  bus.Subscribe([&](const Measurement& m) { b.push_back(HeaderOf(m).t.us()); });
  for (int64_t t : {10, 20, 30, 40}) {
    AltimeterMeasurement m;
    m.sensor = "alt";
    m.t = SimTime::FromMicroseconds(t);
    bus.Publish(m);
  }
  bus.DeliverUpTo(25);
  EXPECT_EQ(a, (std::vector<int64_t>{10, 20}));
  EXPECT_EQ(bus.pending(), 2u);
  bus.DeliverUpTo(40);
  EXPECT_EQ(a, (std::vector<int64_t>{10, 20, 30, 40}));
  EXPECT_EQ(a, b);
  EXPECT_EQ(bus.delivered(), 4);
}

ConfigNode ScenarioWith(const std::string& extra) {
  const std::string text =
      "vehicle: " + (testing::SourceDir() / "data/vehicles/lsam.yaml").string() +
      "\nsite: {lat_deg: 0, lon_deg: 23.5}\n" + extra;
  return ConfigNode::LoadString(text, "scenario.yaml", testing::SourceDir());
}

std::string ConfigErrorOf(const std::string& extra) {
  try {
    LoadScenario(ScenarioWith(extra));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, NavOnboardMapAndDivertBlocks) {
  const ScenarioConfig s = LoadScenario(
      ScenarioWith("nav: {mode: perfect}\nonboard_map: {spacing_m: 90, noise_sigma_m: 0.5}\n"
                   "divert: {at_height_m: 400, site_en_m: [10, -20]}\n"));
  EXPECT_EQ(s.nav_mode, NavMode::kPerfect);
  EXPECT_EQ(s.onboard_map.spacing_m, 90.0);
  EXPECT_EQ(s.onboard_map.noise_sigma_m, 0.5);
  ASSERT_TRUE(s.divert.has_value());
  EXPECT_EQ(s.divert->at_height_m, 400.0);
  EXPECT_EQ(s.divert->site_en_L, Eigen::Vector2d(10, -20));
  const std::string resolved = FormatResolvedScenario(s);
  EXPECT_NE(resolved.find("nav: {mode: perfect}"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("divert: {at_height_m: 400, site_en_m: [10, -20]}"), std::string::npos);
  // Defaults: perfect navigation, the resampled truth, no divert.
  const ScenarioConfig d = LoadScenario(ScenarioWith(""));
  EXPECT_EQ(d.nav_mode, NavMode::kPerfect);
  EXPECT_TRUE(d.onboard_map.dem.empty());
  EXPECT_FALSE(d.divert.has_value());
}

TEST(Scenario, BadFlightSoftwareBlocksNameTheKey) {
  EXPECT_NE(ConfigErrorOf("nav: {mode: kalman}\n").find("nav.mode"), std::string::npos);
  EXPECT_NE(ConfigErrorOf("nav: {mode: filter}\n").find("nav.mode"), std::string::npos);
  EXPECT_NE(ConfigErrorOf("nav: {rate: 3}\n").find("nav.rate"), std::string::npos);
  EXPECT_NE(ConfigErrorOf("onboard_map: {noise_sigma_m: -1}\n").find("onboard_map.noise_sigma_m"),
            std::string::npos);
  EXPECT_NE(ConfigErrorOf("divert: {at_height_m: 500, site_en_m: [1]}\n").find("divert.site_en_m"),
            std::string::npos);
  EXPECT_NE(ConfigErrorOf("divert: {at_height_m: 500}\n").find("divert.site_en_m"),
            std::string::npos);
  EXPECT_NE(ConfigErrorOf("perfect_nav: true\n").find("perfect_nav"), std::string::npos);
}

// A terrain with a closed form: h = 10 sin(lat * 1e4) + 5 cos(lon * 1e4).
class WavyTerrain final : public TerrainSource {
 public:
  double CalcHeight(double lat, double lon) const override {
    return 10.0 * std::sin(lat * 1e4) + 5.0 * std::cos(lon * 1e4);
  }
  bool Covers(double, double) const override { return true; }
  GeoBox bounds() const override { return GeoBox{}; }
  double resolution_m() const override { return 1.0; }
  std::string description() const override { return "wavy"; }
};

TEST(OnboardMap, ResampledTruthHitsThePostsAndInterpolatesBetween) {
  const WavyTerrain truth;
  const double lat0 = 0.1, lon0 = 0.4;
  const ResampledTerrain map(truth, lat0, lon0, 60.0, 0.0, 0.0, 1);
  // On the site post: exactly the truth.
  EXPECT_EQ(map.CalcHeight(lat0, lon0), truth.CalcHeight(lat0, lon0));
  // Between posts it differs from the truth (coarser), but by less than the
  // relief over one post spacing.
  const double dlat = 60.0 / Ellipsoid::Moon().a();
  const double mid = map.CalcHeight(lat0 + 0.5 * dlat, lon0);
  EXPECT_NEAR(mid, 0.5 * (truth.CalcHeight(lat0, lon0) + truth.CalcHeight(lat0 + dlat, lon0)),
              1e-9);
  EXPECT_NE(mid, truth.CalcHeight(lat0 + 0.5 * dlat, lon0));
}

// A terrain whose heights depend on the posts asked for: fine ripples that
// posts 10 m or more apart do not hold.
class LeveledTerrain final : public TerrainSource {
 public:
  double CalcHeight(double lat, double lon) const override { return CalcHeightAt(lat, lon, 0.0); }
  double CalcHeightAt(double lat, double lon, double spacing_m) const override {
    const double coarse = 10.0 * std::sin(lat * 1e4) + 5.0 * std::cos(lon * 1e4);
    return spacing_m >= 10.0 ? coarse : coarse + 0.7 * std::sin(lat * 3e6) * std::cos(lon * 3e6);
  }
  bool has_levels_of_detail() const override { return true; }
  bool Covers(double, double) const override { return true; }
  GeoBox bounds() const override { return GeoBox{}; }
  double resolution_m() const override { return 0.1; }
  std::string description() const override { return "leveled"; }
};

TEST(OnboardMap, OverDetailAtEveryScaleThePostsHoldWhatTheirSpacingHolds) {
  const LeveledTerrain truth;
  const double lat0 = 0.1, lon0 = 0.4;
  const ResampledTerrain map(truth, lat0, lon0, 60.0, 0.0, 0.0, 1);
  const double dlat = 60.0 / Ellipsoid::Moon().a();
  for (int i = -3; i <= 3; ++i) {
    const double lat = lat0 + i * dlat;
    EXPECT_EQ(map.CalcPostHeight(i, 0), truth.CalcHeightAt(lat, lon0, 60.0));
    // Not point samples of the finest ripples.
    EXPECT_NE(map.CalcPostHeight(i, 0), truth.CalcHeight(lat, lon0)) << i;
  }
}

TEST(OnboardMap, ErrorModelHasItsStatisticsAndIsDeterministic) {
  const WavyTerrain truth;
  const ResampledTerrain a(truth, 0.0, 0.0, 30.0, 2.0, 0.5, 42);
  const ResampledTerrain b(truth, 0.0, 0.0, 30.0, 2.0, 0.5, 42);
  double sum = 0.0, sum2 = 0.0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const double e = a.CalcPostHeight(i, -i) - truth.CalcHeight(i * 30.0 / Ellipsoid::Moon().a(),
                                                                -i * 30.0 / Ellipsoid::Moon().a());
    EXPECT_EQ(a.CalcPostHeight(i, -i), b.CalcPostHeight(i, -i));
    sum += e;
    sum2 += e * e;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 2.0, 4.0 * 0.5 / std::sqrt(n));  // the bias
  EXPECT_NEAR(sd, 0.5, 4.0 * 0.5 / std::sqrt(2.0 * n));
}

// The flight software (guidance/, nav/, trn/, hda/) never includes truth: no
// simulator, sensor-model or ray-casting header, and not the truth state.
TEST(FlightSoftwareBoundary, NoTruthIncludes) {
  const std::regex include(R"re(^\s*#\s*include\s*"([^"]+)")re");
  int files = 0;
  for (const char* module : {"guidance", "nav", "trn", "hda"}) {
    const fs::path dir = testing::SourceDir() / module;
    if (!fs::exists(dir)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      const std::string ext = entry.path().extension().string();
      if (ext != ".h" && ext != ".cpp") continue;
      ++files;
      std::ifstream in(entry.path());
      std::string line;
      while (std::getline(in, line)) {
        std::smatch m;
        if (!std::regex_search(line, m, include)) continue;
        const std::string h = m[1];
        const bool trn_map_maker = std::string(module) == "trn" && h.rfind("render/", 0) == 0;
        EXPECT_FALSE(h.rfind("sim/", 0) == 0 || h.rfind("sensors/", 0) == 0 ||
                     (h.rfind("render/", 0) == 0 && !trn_map_maker) || h == "core/state.h" ||
                     h == "env/terrain_stack.h" || h == "env/procedural.h")
            << entry.path() << " includes " << h;
      }
    }
  }
  EXPECT_GT(files, 3);
}

}  // namespace
}  // namespace trnsim

// The LIDAR sensors and the IMU as run models: built from a scenario block,
// ticked over a flat plane (analytic ranges), publishing measurements without
// truth, streaming their logs, committing them at the end.

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "core/output.h"
#include "sim/scheduler.h"
#include "tests/sensors/lidar_test_scene.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

struct Rig {
  fs::path dir;
  testing::PlaneScene plane = testing::MakePlaneScene(0.0, 0.0, 0.0);
  RngStreams streams{3, 0};
  std::vector<std::unique_ptr<ScheduledModel>> models;
  ModelContext ctx;

  explicit Rig(const std::string& block) : dir(testing::MakeTempDir("lidar_models")) {
    const std::string sensors = (testing::SourceDir() / "data/sensors").string();
    const ConfigNode root = ConfigNode::LoadString("sensors:\n" + block, "scenario.yaml", sensors);
    ModelBuildContext build;
    build.streams = &streams;
    build.out_dir = dir;
    models = MakeDefaultModelRegistry().MakeModels(root.Child("sensors"), build);
    ctx.phase = FlightPhase::kApproach;
    ctx.terrain = plane.plane.get();
    ctx.ray_caster = plane.scene.get();
    ctx.landing_frame = &plane.L;
  }
  // Truth hovering h metres above the site, body z up (thrust axis), x East.
  KinematicState Hover(double h, double t_s) const {
    KinematicState k;
    k.t = SimTime::FromSeconds(t_s);
    k.p_MB_M = plane.L.ToM(Eigen::Vector3d(0, 0, h));
    Eigen::Matrix3d R_LB = Eigen::Matrix3d::Identity();
    k.R_MB = plane.L.R_ML() * R_LB;
    return k;
  }
};

TEST(LidarRunModels, LaserAltimeterRangesMatchThePlaneAndStream) {
  Rig rig("  la: {type: laser_altimeter, sensor: laser_altimeter.yaml, rate_hz: 5}\n");
  ASSERT_EQ(rig.models.size(), 1u);
  ScheduledModel& m = *rig.models[0];
  EXPECT_EQ(m.period(), SimTime::FromSeconds(0.2));
  EXPECT_TRUE(m.RunsInPhase(FlightPhase::kBraking));
  EXPECT_FALSE(m.RunsInPhase(FlightPhase::kDescentCoast));
  for (int i = 0; i < 5; ++i) {
    // The shipped mounting looks along -z_B: down, with the thrust axis up.
    const KinematicState k = rig.Hover(300.0, 0.2 * (i + 1));
    const auto ms = m.Update(k.t, k, {}, rig.ctx);
    ASSERT_EQ(ms.size(), 1u);
    const auto& la = std::get<LaserAltimeterMeasurement>(ms[0]);
    EXPECT_EQ(la.sensor, "la");
    EXPECT_TRUE(la.valid);
    for (const BeamMeasurement& b : la.beams) {
      ASSERT_TRUE(b.valid);
      // Range to a horizontal plane 300 m below along dir_M: 300 / cos(off-nadir).
      const double cos_off = -b.dir_M.dot(rig.plane.L.R_ML().col(2));
      ASSERT_GT(cos_off, 0.5);
      EXPECT_NEAR(b.range_m, 300.0 / cos_off, 6.0 * b.range_sigma_m + 1.0) << "beam";
      EXPECT_GT(b.range_sigma_m, 0.0);
      EXPECT_NEAR(b.dir_M.norm(), 1.0, 1e-12);
    }
  }
  EXPECT_EQ(m.samples(), 5);
  // Streamed to the partial log, committed at the end.
  EXPECT_TRUE(fs::exists(rig.dir / "sensors" / "la.csv.partial"));
  EXPECT_FALSE(fs::exists(rig.dir / "sensors" / "la.csv"));
  m.Finish();
  EXPECT_TRUE(fs::exists(rig.dir / "sensors" / "la.csv"));
  EXPECT_FALSE(fs::exists(rig.dir / "sensors" / "la.csv.partial"));
  const std::string csv = ReadTextFile(rig.dir / "sensors" / "la.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6);  // header + 5 rows
}

TEST(LidarRunModels, DopplerLidarMeasuresTheDescentRate) {
  Rig rig("  ndl: {type: ndl, sensor: ndl.yaml, rate_hz: 5}\n");
  ScheduledModel& m = *rig.models[0];
  KinematicState k = rig.Hover(500.0, 1.0);
  k.v_MB_M = rig.plane.L.R_ML() * Eigen::Vector3d(0, 0, -10.0);  // descending at 10 m/s
  const auto ms = m.Update(k.t, k, {}, rig.ctx);
  ASSERT_EQ(ms.size(), 1u);
  const auto& d = std::get<DopplerLidarMeasurement>(ms[0]);
  ASSERT_TRUE(d.valid);
  ASSERT_EQ(d.beams.size(), 3u);
  // The velocity in M from the measured v_S: 10 m/s down, to the noise.
  const Eigen::Vector3d v_M = d.R_MS * d.v_S_mps;
  EXPECT_NEAR((rig.plane.L.R_ML().transpose() * v_M).z(), -10.0, 0.1);
  for (const BeamMeasurement& b : d.beams) {
    EXPECT_TRUE(b.valid);
    EXPECT_NEAR(b.dir_M.dot(d.R_MS * b.dir_S), 1.0, 1e-12);
    EXPECT_GT(b.los_sigma_mps, 0.0);
  }
  m.Finish();
  EXPECT_TRUE(fs::exists(rig.dir / "sensors" / "ndl.csv"));
}

TEST(LidarRunModels, FlashLidarFramesAreWrittenAsTheyAreTaken) {
  Rig rig("  fl: {type: flash_lidar, sensor: flash_lidar.yaml, rate_hz: 1, max_frames: 2}\n");
  ScheduledModel& m = *rig.models[0];
  for (int i = 0; i < 3; ++i) {
    const KinematicState k = rig.Hover(200.0, 1.0 + i);
    if (!m.IsActive(FlightPhase::kApproach, k)) {
      EXPECT_EQ(i, 2);  // max_frames reached
      continue;
    }
    const auto ms = m.Update(k.t, k, {}, rig.ctx);
    ASSERT_EQ(ms.size(), 1u);
    const auto& f = std::get<FrameMeasurement>(ms[0]);
    EXPECT_TRUE(f.valid);
    EXPECT_GT(f.valid_pixels, 0);
    // The frame folder is complete before the next tick.
    EXPECT_TRUE(fs::exists(rig.dir / f.product / "frame.json")) << f.product;
    EXPECT_TRUE(fs::exists(rig.dir / f.product / "cloud_M.pcd")) << f.product;
  }
  EXPECT_EQ(m.samples(), 2);
  m.Finish();
  const std::string index = ReadTextFile(rig.dir / "sensors" / "fl.csv");
  EXPECT_NE(index.find("frame_0001"), std::string::npos) << index;
}

TEST(LidarRunModels, ImuIsDenseSampledAndLogsTruthBesideTheMeasurement) {
  Rig rig("  imu: {sensor: imu.yaml}\n");
  ScheduledModel& m = *rig.models[0];
  EXPECT_EQ(m.sampling(), ModelSampling::kDenseOutput);
  EXPECT_EQ(m.period(), SimTime::FromMicroseconds(10000));
  TruthExtras x;
  x.f_B_mps2 = Eigen::Vector3d(0, 0, 3.0);
  double mean_fz = 0.0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const KinematicState k = rig.Hover(100.0, 0.01 * (i + 1));
    const auto ms = m.Update(k.t, k, x, rig.ctx);
    ASSERT_EQ(ms.size(), 1u);
    const auto& imu = std::get<ImuMeasurement>(ms[0]);
    EXPECT_EQ(imu.sensor, "imu");
    EXPECT_NEAR(imu.dt_s, 0.01, 1e-12);
    mean_fz += imu.f_B_mps2.z() / n;
    // At rest on the rotating Moon the gyro sees the Moon's rate (plus errors).
    EXPECT_NEAR(imu.w_IB_B_radps.norm(), 0.0, 1e-3);
  }
  // 3 m/s^2 within the bias (300 ug) and scale budget: 4 sigma.
  EXPECT_NEAR(mean_fz, 3.0, 4.0 * (300e-6 * 9.80665 + 3.0 * 300e-6) + 0.002);
  m.Finish();
  const std::string csv = ReadTextFile(rig.dir / "sensors" / "imu.csv");
  EXPECT_EQ(csv.rfind("t_s,dt_s,truth_fx_B_mps2", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), n + 1);
}

TEST(LidarRunModels, BadBlocksNameTheKey) {
  for (const char* block : {"  fl: {type: flash_lidar, sensor: flash_lidar.yaml, pointing: up}\n",
                            "  ndl: {type: ndl, sensor: ndl.yaml, phases: [hover]}\n",
                            "  la: {type: laser_altimeter}\n", "  imu: {rate_hz: -1}\n"}) {
    EXPECT_THROW(Rig{block}, ConfigError) << block;
  }
}

}  // namespace
}  // namespace trnsim

// Motion compensation of the in-loop hazard map on the navigation estimate
// (sim/hda_model.h): a frame of a flat site with one block, placed in M with
// an estimate that is off by a known offset, gives a map in which the block
// and the ground have moved by exactly that offset, as they would in flight.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "env/gravity_sh.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "guidance/descent_guidance.h"
#include "sensors/point_cloud_io.h"
#include "sim/flight_software.h"
#include "sim/hda_model.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

// A navigation source whose estimate is truth (the sensor at rest over the
// site) plus a fixed offset.
class OffsetNav final : public NavSource {
 public:
  OffsetNav(const Eigen::Vector3d& p_true_M, const Eigen::Vector3d& offset_M)
      : p_(p_true_M + offset_M) {}
  std::string name() const override { return "offset"; }
  void Process(const Measurement&) override {}
  NavEstimate CalcEstimate(double t_s) override {
    NavEstimate e;
    e.t_s = t_s;
    e.p_MB_M = p_;
    e.v_MB_M.setZero();
    e.mass_kg = 30000.0;
    e.valid = true;
    return e;
  }

 private:
  Eigen::Vector3d p_;
};

struct MapOfBlock {
  Eigen::Vector2d block_en_m;  // centre of the cells higher than 0.5 m above the ground
  double ground_z_m = 0.0;     // median height of the map
};

// The block (2 x 2 m, 1 m high) at (5, 5) m East/North of the site, seen
// from 80 m straight above the site; the map built with the estimate off by
// offset_L.
MapOfBlock MapWithNavOffset(const Eigen::Vector3d& offset_L) {
  const LandingFrame L(0.0, 0.4);
  const Eigen::Vector3d p_MS_M = L.ToM(Eigen::Vector3d(0.0, 0.0, 80.0));
  // Sensor frame S: z down (boresight), x East, y South.
  Eigen::Matrix3d R_LS;
  R_LS << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d R_MS = L.R_ML() * R_LS;
  std::vector<Eigen::Vector3d> cloud_S;
  for (double e = -25.0; e <= 25.0; e += 0.08) {
    for (double n = -25.0; n <= 25.0; n += 0.08) {
      const bool block = std::abs(e - 5.0) <= 1.0 && std::abs(n - 5.0) <= 1.0;
      const Eigen::Vector3d p_L(e, n, block ? 1.0 : 0.0);
      cloud_S.push_back(R_MS.transpose() * (L.ToM(p_L) - p_MS_M));
    }
  }
  const fs::path run = testing::MakeTempDir("hda_model");
  fs::create_directories(run / "f0");
  WritePcd(run / "f0" / "cloud_S.pcd", cloud_S, {}, false);

  const PointMassGravity gravity(4.9028e12);
  ThrustLimits limits;
  limits.rated_thrust_n = 1e5;
  DescentGuidance guidance(DescentGuidanceConfig{}, L, 0.0, gravity, limits);
  OffsetNav nav(p_MS_M, L.R_ML() * offset_L);
  const EllipsoidTerrain map;
  FlightSoftware fsw(nav, guidance, map);
  HdaLoopConfig cfg;
  cfg.frames = 1;
  cfg.map.vehicle.footprint_diameter_m = 4.0;
  cfg.map.max_region_size_m = 40.0;
  HdaFlightModel hda(cfg, run);
  hda.Attach(fsw);
  fsw.StartPhase(FlightPhase::kApproach, 10.0);
  FrameMeasurement m;
  m.sensor = cfg.sensor;
  m.t = SimTime::FromSeconds(10.0);
  m.valid = true;
  m.product = "f0";
  m.R_MS = R_MS;
  fsw.bus().Publish(m);
  fsw.bus().DeliverUpTo(m.t.us());
  EXPECT_TRUE(hda.error().empty()) << hda.error();
  if (!hda.result()) {
    ADD_FAILURE() << "no map";
    return {};
  }
  const ElevationGrid& g = hda.result()->elevation;
  std::vector<float> z;
  for (float v : g.z_m) {
    if (std::isfinite(v)) z.push_back(v);
  }
  EXPECT_GT(z.size(), 10000u);
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  MapOfBlock out;
  out.ground_z_m = z[z.size() / 2];
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0;
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      if (g.at(i, j) > out.ground_z_m + 0.5) {
        sum += Eigen::Vector2d(g.e_of(j), g.n_of(i));
        ++count;
      }
    }
  }
  EXPECT_GT(count, 200);  // about (2 m / 0.1 m)^2 cells
  out.block_en_m = sum / std::max(count, 1);
  return out;
}

TEST(HdaModel, MapMovesWithTheNavigationError) {
  const MapOfBlock exact = MapWithNavOffset(Eigen::Vector3d::Zero());
  EXPECT_NEAR(exact.block_en_m.x(), 5.0, 0.1);
  EXPECT_NEAR(exact.block_en_m.y(), 5.0, 0.1);
  EXPECT_NEAR(exact.ground_z_m, 0.0, 0.02);
  const Eigen::Vector3d offset(3.0, -2.0, 1.5);
  const MapOfBlock off = MapWithNavOffset(offset);
  EXPECT_NEAR(off.block_en_m.x() - exact.block_en_m.x(), offset.x(), 0.1);
  EXPECT_NEAR(off.block_en_m.y() - exact.block_en_m.y(), offset.y(), 0.1);
  EXPECT_NEAR(off.ground_z_m - exact.ground_z_m, offset.z(), 0.02);
}

}  // namespace
}  // namespace trnsim

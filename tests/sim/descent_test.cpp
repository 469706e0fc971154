// End-to-end descents with local doubles (point-mass gravity, the bare
// ellipsoid as terrain): targeting, guidance accuracy and the reference's
// acceptance numbers for both vehicles.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "env/gravity.h"
#include "env/terrain.h"
#include "sim/flight.h"
#include "sim/targeter.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

struct Descent {
  TargetingResult targeting;
  FlightResult flight;
};

Descent Fly(const std::string& vehicle_file, double lat_deg, double lon_deg, double azimuth_deg,
            BurnModel burn = BurnModel::kImpulsive) {
  static const std::unique_ptr<GravityModel> gravity = MakeGravityModel("point-mass", 0);
  static const EllipsoidTerrain terrain;
  const VehicleConfig vehicle =
      LoadVehicleFile(testing::SourceDir() / "data/vehicles" / vehicle_file);
  const LandingFrame L(lat_deg * kDegToRad, lon_deg * kDegToRad);
  FlightWorld world;
  world.gravity = gravity.get();
  world.terrain = &terrain;
  world.landing_frame = &L;
  world.site_height_m = 0.0;
  world.vehicle = &vehicle;
  OrbitConfig orbit;
  DescentGuidanceConfig guidance;
  guidance.approach.azimuth_rad = azimuth_deg * kDegToRad;
  FlightOptions opt;
  opt.burn_model = burn;
  TargetingConfig tc;
  FlightOptions topt = opt;
  topt.stop_after = FlightPhase::kBraking;
  topt.measure_periapsis = true;
  topt.limit_propellant = false;
  FlightSimulator tsim(world, orbit, guidance, topt);
  const FlightPlan guess =
      CalcInitialGuess(tsim, tc, vehicle, opt.pdi_altitude_m, gravity->gm(),
                       orbit.initial_phase_rad, guidance.approach.gate_range_m);
  Descent d;
  d.targeting = SolveFlightPlan(tsim, tc, guess, [](const std::string&) {});
  opt.measure_periapsis = true;
  FlightSimulator sim(world, orbit, guidance, opt);
  d.flight = sim.Fly(d.targeting.plan);
  return d;
}

void ExpectAccurateLanding(const Descent& d) {
  ASSERT_TRUE(d.targeting.success) << d.targeting.message;
  ASSERT_EQ(d.flight.outcome, Outcome::kLanded) << d.flight.reason;
  const EventRecord* td = d.flight.FindEvent("touchdown");
  ASSERT_NE(td, nullptr);
  EXPECT_LT(td->p_L.head<2>().norm(), 1.0);
  EXPECT_LE(std::abs(td->v_L.z()), 1.0);
  EXPECT_LE(td->v_L.head<2>().norm(), 0.5);
  EXPECT_NEAR(td->height_m, 0.0, 1e-3);
  const EventRecord* pdi = d.flight.FindEvent("pdi");
  ASSERT_NE(pdi, nullptr);
  EXPECT_NEAR(pdi->altitude_m, 19300.0, 300.0);
  const EventRecord* ap = d.flight.FindEvent("approach");
  ASSERT_NE(ap, nullptr);
  EXPECT_NEAR(ap->altitude_m, 1200.0, 5.0);
  const EventRecord* vd = d.flight.FindEvent("vertical_descent");
  ASSERT_NE(vd, nullptr);
  EXPECT_NEAR(vd->altitude_m, 97.0, 0.5);
  EXPECT_LT(d.flight.gate_position_error_L.norm(), 25.0);
  EXPECT_LT(d.flight.gate_velocity_error_L.norm(), 1.0);
  // Event order.
  EXPECT_LT(d.flight.FindEvent("deorbit")->t_s, pdi->t_s);
  EXPECT_LT(pdi->t_s, ap->t_s);
  EXPECT_LT(ap->t_s, vd->t_s);
  EXPECT_LT(vd->t_s, td->t_s);
}

TEST(Descent, LsamLandsOnTargetWithTheReferenceMassAndKeplerPeriapsis) {
  const Descent d = Fly("lsam.yaml", 0.0, 23.5, 90.0);
  ExpectAccurateLanding(d);
  // Landed mass 27,155 kg +- 3 % (REFERENCE.md).
  EXPECT_NEAR(d.flight.final_state.y[6], 27155.0, 0.03 * 27155.0);
  // Periapsis after the burn against the two-body prediction (point mass).
  const Eigen::Vector3d p = d.flight.post_deorbit.y.head<3>();
  const Eigen::Vector3d v_I =
      d.flight.post_deorbit.y.segment<3>(3) + MoonAngularVelocity().cross(p);
  const double mu = MoonConstants::kGM_m3ps2;
  const double a = -mu / (2.0 * (0.5 * v_I.squaredNorm() - mu / p.norm()));
  const double e = (((v_I.squaredNorm() - mu / p.norm()) * p - p.dot(v_I) * v_I) / mu).norm();
  const double rp_kepler = a * (1.0 - e);
  const double rp_sim = Ellipsoid::Moon().a() + d.flight.periapsis_altitude_m;  // equatorial orbit
  EXPECT_LT(std::abs(rp_sim - rp_kepler), 2000.0);
  EXPECT_LT(std::abs(rp_sim - rp_kepler), 1.0);  // what it actually reaches
  // The de-orbit delta-V the targeter needs for a 19 km periapsis from 100 km.
  EXPECT_NEAR(d.targeting.plan.deorbit_delta_v_mps, 18.0, 1.0);
}

TEST(Descent, RoboticLanderLandsOnTarget) {
  const Descent d = Fly("robotic.yaml", 0.0, 23.5, 90.0);
  ExpectAccurateLanding(d);
  EXPECT_GT(d.flight.final_state.y[6],
            LoadVehicleFile(testing::SourceDir() / "data/vehicles/robotic.yaml").dry_mass_kg());
}

TEST(Descent, TargetsAnyLatitudeAndAzimuthWithAFiniteBurn) {
  // A mid-latitude site approached from the south-west, finite de-orbit burn.
  const Descent d = Fly("lsam.yaml", -35.0, 140.0, 30.0, BurnModel::kFinite);
  ExpectAccurateLanding(d);
  EXPECT_NE(d.flight.FindEvent("deorbit_cutoff"), nullptr);
}

}  // namespace
}  // namespace trnsim

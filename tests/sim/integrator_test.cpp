// Tests of the RK45 integrator and the 3DOF dynamics against closed forms.

#include "sim/integrator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "env/gravity.h"
#include "env/moon.h"
#include "sim/flight.h"

namespace trnsim {
namespace {

constexpr double kGm = MoonConstants::kGM_m3ps2;
constexpr double kInvariantTolerance = 1e-9;  // relative drift over one orbit
constexpr double kEventTolerance_s = 1e-3;    // the requirement (< 1 ms)

// Inertial position and velocity of a state integrated in the rotating frame M.
void ToInertial(double t, const SimState& y, Eigen::Vector3d* p_I, Eigen::Vector3d* v_I) {
  const Eigen::Matrix3d R_IM = CalcRotationIM(t);
  const Eigen::Vector3d p = y.head<3>();
  *p_I = R_IM * p;
  *v_I = R_IM * (y.segment<3>(3) + MoonAngularVelocity().cross(p));
}

SimState EllipseStart(double rp, double ra, double incl_rad) {
  // Periapsis state of an orbit with periapsis rp, apoapsis ra, in I = M at t = 0.
  const double a = 0.5 * (rp + ra);
  const double vp = std::sqrt(kGm * (2.0 / rp - 1.0 / a));
  const Eigen::Vector3d p_I(rp, 0.0, 0.0);
  const Eigen::Vector3d v_I(0.0, vp * std::cos(incl_rad), vp * std::sin(incl_rad));
  SimState y = SimState::Zero();
  y.head<3>() = p_I;
  y.segment<3>(3) = v_I - MoonAngularVelocity().cross(p_I);
  y[6] = 1000.0;
  return y;
}

TEST(Integrator, CoastConservesEnergyAndAngularMomentumOverOneOrbit) {
  const auto gravity = MakeGravityModel("point-mass", 0);
  const double rp = 1738540.0 + 19000.0, ra = 1738540.0 + 100000.0;
  const SimState y0 = EllipseStart(rp, ra, 0.3);
  const double a = 0.5 * (rp + ra);
  const double period = 2.0 * kPi * std::sqrt(a * a * a / kGm);
  Rk45Options opt;
  opt.rel_tol = 1e-13;
  opt.abs_tol_position_m = 1e-7;
  opt.abs_tol_velocity_mps = 1e-10;
  DormandPrince45 rk(opt);
  const Derivative f = [&](double, const SimState& y) {
    return CalcStateDerivative(*gravity, y, 0.0, Eigen::Vector3d::UnitZ(), 0.0);
  };
  const IntegrationResult r = rk.Integrate(f, 0.0, y0, period);
  Eigen::Vector3d p0, v0, p1, v1;
  ToInertial(0.0, y0, &p0, &v0);
  ToInertial(r.t, r.y, &p1, &v1);
  const double e0 = 0.5 * v0.squaredNorm() - kGm / p0.norm();
  const double e1 = 0.5 * v1.squaredNorm() - kGm / p1.norm();
  const Eigen::Vector3d h0 = p0.cross(v0), h1 = p1.cross(v1);
  EXPECT_LT(std::abs(e1 - e0) / std::abs(e0), kInvariantTolerance);
  EXPECT_LT((h1 - h0).norm() / h0.norm(), kInvariantTolerance);
  // Back at periapsis after one period.
  EXPECT_LT((p1 - p0).norm(), 1e-3 * rp * 1e-3);
  EXPECT_GT(r.steps, 10);
}

TEST(Integrator, LocatesAConstantAccelerationCrossingToBelowAMillisecond) {
  // z'' = -g from z0 with v0 up: z = 20 is crossed (descending) at
  // t* = (v0 + sqrt(v0^2 + 2 g (z0 - 20))) / g.
  const double g = 1.62, z0 = 100.0, v0 = 7.0;
  const Derivative f = [&](double, const SimState& y) {
    SimState d = SimState::Zero();
    d[2] = y[5];
    d[5] = -g;
    return d;
  };
  SimState y0 = SimState::Zero();
  y0[2] = z0;
  y0[5] = v0;
  DormandPrince45 rk;
  rk.set_next_step_s(3.0);
  const std::vector<EventFunction> events{
      {"z20", [](double, const SimState& y) { return y[2] - 20.0; }, -1}};
  const IntegrationResult r = rk.Integrate(f, 0.0, y0, 100.0, events);
  const double t_star = (v0 + std::sqrt(v0 * v0 + 2.0 * g * (z0 - 20.0))) / g;
  ASSERT_EQ(r.event_index, 0);
  EXPECT_LT(std::abs(r.t - t_star), kEventTolerance_s);
  EXPECT_LT(std::abs(r.t - t_star), 1e-6);  // what it actually reaches
  EXPECT_NEAR(r.y[2], 20.0, 1e-5);
  EXPECT_GE(r.t, t_star - 1e-9);  // never before the crossing
}

TEST(Integrator, LocatesAKeplerRadiusCrossingToBelowAMillisecond) {
  // Time from periapsis to radius r on an ellipse, by Kepler's equation.
  const auto gravity = MakeGravityModel("point-mass", 0);
  const double rp = 1738540.0 + 19000.0, ra = 1738540.0 + 100000.0;
  const double a = 0.5 * (rp + ra), e = (ra - rp) / (ra + rp);
  const double r_event = 1738540.0 + 60000.0;
  const double E = std::acos((1.0 - r_event / a) / e);
  const double t_star = (E - e * std::sin(E)) / std::sqrt(kGm / (a * a * a));
  const Derivative f = [&](double, const SimState& y) {
    return CalcStateDerivative(*gravity, y, 0.0, Eigen::Vector3d::UnitZ(), 0.0);
  };
  DormandPrince45 rk;
  const std::vector<EventFunction> events{
      {"r", [&](double, const SimState& y) { return y.head<3>().norm() - r_event; }, +1}};
  const IntegrationResult r = rk.Integrate(f, 0.0, EllipseStart(rp, ra, 0.0), 10000.0, events);
  ASSERT_EQ(r.event_index, 0);
  EXPECT_LT(std::abs(r.t - t_star), kEventTolerance_s);
}

TEST(Integrator, DenseSamplesMatchDirectIntegration) {
  const auto gravity = MakeGravityModel("point-mass", 0);
  const SimState y0 = EllipseStart(1738540.0 + 19000.0, 1738540.0 + 100000.0, 0.2);
  const Derivative f = [&](double, const SimState& y) {
    return CalcStateDerivative(*gravity, y, 0.0, Eigen::Vector3d::UnitZ(), 0.0);
  };
  std::vector<std::pair<double, SimState>> samples;
  DenseSampler sampler{0, 250'000'000,
                       [&](double t, const SimState& y) { samples.emplace_back(t, y); }};
  DormandPrince45 rk;
  rk.Integrate(f, 0.0, y0, 2000.0, {}, &sampler);
  ASSERT_EQ(samples.size(), 9u);  // 0, 250, ..., 2000 s
  for (const auto& [t, y] : samples) {
    if (t == 0.0) continue;
    DormandPrince45 direct;
    const IntegrationResult r = direct.Integrate(f, 0.0, y0, t);
    EXPECT_LT((r.y.head<3>() - y.head<3>()).norm(), 0.05) << "t = " << t;  // 5 cm over ~1e6 m
  }
}

}  // namespace
}  // namespace trnsim

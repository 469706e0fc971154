#include "guidance/descent_guidance.h"

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace trnsim {
namespace {

TEST(Guidance, QuadraticPlanReachesPositionVelocityAndAccelerationTargets) {
  const Eigen::Vector3d r(-400e3, 2e3, -40e3), v(1680.0, -3.0, 120.0);
  PhaseTarget target;
  target.p_L = Eigen::Vector3d(-2000.0, 0.0, 1200.0);
  target.v_L = Eigen::Vector3d(66.7, 0.0, -33.8);
  target.a_L = Eigen::Vector3d(-1.1, 0.0, 0.5);
  const double T = 300.0;
  const QuadraticPlan p = CalcQuadraticPlan(r, v, target, T);
  // Integrate the polynomial analytically to T.
  const Eigen::Vector3d vT = v + p.c0 * T + p.c1 * T * T / 2 + p.c2 * T * T * T / 3;
  const Eigen::Vector3d rT =
      r + v * T + p.c0 * T * T / 2 + p.c1 * T * T * T / 6 + p.c2 * T * T * T * T / 12;
  EXPECT_TRUE(testing::CompareMatrices(p.At(T), target.a_L, 1e-9));
  EXPECT_TRUE(testing::CompareMatrices(vT, target.v_L, 1e-7));
  EXPECT_TRUE(testing::CompareMatrices(rT, target.p_L, 1e-4));
  // Apollo's closed form for c0.
  const Eigen::Vector3d c0 =
      target.a_L - 6.0 * (target.v_L + v) / T + 12.0 * (target.p_L - r) / (T * T);
  EXPECT_TRUE(testing::CompareMatrices(p.c0, c0, 1e-10));
}

TEST(Guidance, PhaseNamesRoundTrip) {
  for (FlightPhase p : {FlightPhase::kOrbit, FlightPhase::kDeorbitBurn, FlightPhase::kDescentCoast,
                        FlightPhase::kBraking, FlightPhase::kApproach,
                        FlightPhase::kVerticalDescent, FlightPhase::kLanded}) {
    EXPECT_EQ(StringToFlightPhase(FlightPhaseToString(p)), p);
  }
  EXPECT_THROW(StringToFlightPhase("hover"), std::invalid_argument);
}

}  // namespace
}  // namespace trnsim

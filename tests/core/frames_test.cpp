#include "core/frames.h"

#include <gtest/gtest.h>

#include <limits>

#include "core/sim_time.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {
constexpr double kTol = 1e-14;

TEST(Frames, RotZMapsBToA) {
  // B rotated +90 deg about z: B's x axis is A's y axis.
  const Eigen::Vector3d x_B(1, 0, 0);
  EXPECT_TRUE(testing::CompareMatrices(RotZ(kPi / 2) * x_B, Eigen::Vector3d(0, 1, 0), kTol));
}

TEST(Frames, RollPitchYawComposes) {
  const Eigen::Matrix3d R = RotationFromRollPitchYaw(0.1, -0.2, 0.3);
  EXPECT_TRUE(testing::CompareMatrices(R * R.transpose(), Eigen::Matrix3d::Identity(), kTol));
  EXPECT_NEAR(R.determinant(), 1.0, kTol);
  EXPECT_TRUE(testing::CompareMatrices(R, RotZ(0.3) * RotY(-0.2) * RotX(0.1), kTol));
}

TEST(Frames, SkewIsCrossProduct) {
  const Eigen::Vector3d a(1, 2, 3), b(-4, 5, 0.5);
  EXPECT_TRUE(testing::CompareMatrices(Skew(a) * b, a.cross(b), kTol));
}

TEST(Frames, PoseProblemsAreNamed) {
  const Pose good = MakePose(RotationFromRollPitchYaw(0.1, -0.2, 0.3), {1, 2, 3});
  EXPECT_EQ(DescribePoseProblem(good), "");
  Pose scaled = good;
  scaled.linear() *= 2.0;
  EXPECT_NE(DescribePoseProblem(scaled).find("not orthonormal"), std::string::npos);
  Pose mirrored = good;
  mirrored.linear().col(2) *= -1.0;
  EXPECT_NE(DescribePoseProblem(mirrored).find("reflection"), std::string::npos);
  Pose nan = good;
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(DescribePoseProblem(nan).find("non-finite"), std::string::npos);
}

TEST(SimTime, RatesAreExactInMicroseconds) {
  const SimTime period = SimTime::PeriodOfRate(5.0);
  EXPECT_EQ(period.us(), 200000);
  SimTime t;
  for (int i = 0; i < 5; ++i) t += period;
  EXPECT_EQ(t, SimTime::FromSeconds(1.0));
  EXPECT_DOUBLE_EQ(SimTime::FromMicroseconds(1500000).seconds(), 1.5);
}

}  // namespace
}  // namespace trnsim

#include "env/moon.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_util.h"

namespace trnsim {
namespace {
constexpr double kRoundTripTol_m = 1e-4;  // 0.1 mm, well inside the 1 mm requirement

TEST(Moon, EllipsoidMatchesTable1) {
  const Ellipsoid& e = Ellipsoid::Moon();
  EXPECT_EQ(e.a(), 1738540.0);
  EXPECT_EQ(e.b(), 1738000.0);
  EXPECT_NEAR(e.CalcCartesian({kPi / 2, 0.3, 0.0}).z(), 1738000.0, 1e-6);
  EXPECT_NEAR(e.CalcCartesian({0.0, 0.0, 0.0}).x(), 1738540.0, 1e-6);
}

TEST(Moon, GeodeticRoundTripEverywhere) {
  const Ellipsoid& e = Ellipsoid::Moon();
  double worst = 0.0;
  for (double lat_deg = -90.0; lat_deg <= 90.0; lat_deg += 0.5) {
    for (double lon_deg : {-180.0, -97.3, 0.0, 45.0, 179.9}) {
      for (double alt : {-10000.0, 0.0, 19300.0, 100000.0, 1.0e6}) {
        const Geodetic g{lat_deg * kDegToRad, lon_deg * kDegToRad, alt};
        const Eigen::Vector3d p = e.CalcCartesian(g);
        const Geodetic back = e.CalcGeodetic(p);
        const Eigen::Vector3d p2 = e.CalcCartesian(back);
        worst = std::max(worst, (p2 - p).norm());
        EXPECT_NEAR(back.alt_m, alt, kRoundTripTol_m);
        // Latitude error as a distance on the surface.
        EXPECT_NEAR((back.lat_rad - g.lat_rad) * e.a(), 0.0, kRoundTripTol_m);
      }
    }
  }
  EXPECT_LT(worst, kRoundTripTol_m);
}

TEST(Moon, PolesAreExact) {
  const Ellipsoid& e = Ellipsoid::Moon();
  const Geodetic n = e.CalcGeodetic(Eigen::Vector3d(0, 0, 1738000.0 + 250.0));
  EXPECT_NEAR(n.lat_rad, kPi / 2, 1e-15);
  EXPECT_NEAR(n.alt_m, 250.0, 1e-6);
  const Geodetic s = e.CalcGeodetic(Eigen::Vector3d(1e-3, 0, -1738000.0));
  EXPECT_NEAR(s.lat_rad, -kPi / 2, 1e-9);
  EXPECT_NEAR(s.alt_m, 0.0, 1e-6);
}

TEST(Moon, LandingFrameIsEastNorthUp) {
  const LandingFrame L(10.0 * kDegToRad, 20.0 * kDegToRad);
  const Eigen::Matrix3d& R = L.R_ML();
  EXPECT_TRUE(testing::CompareMatrices(R.transpose() * R, Eigen::Matrix3d::Identity(), 1e-14));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  // Up is the ellipsoid normal; a point 100 m up in L has altitude 100 m.
  const Geodetic g = L.GeodeticOfL(Eigen::Vector3d(0, 0, 100.0));
  EXPECT_NEAR(g.alt_m, 100.0, 1e-6);
  EXPECT_NEAR(g.lat_rad, 10.0 * kDegToRad, 1e-12);
  // North increases latitude, East increases longitude.
  EXPECT_GT(L.GeodeticOfL(Eigen::Vector3d(0, 1000, 0)).lat_rad, L.lat_rad());
  EXPECT_GT(L.GeodeticOfL(Eigen::Vector3d(1000, 0, 0)).lon_rad, L.lon_rad());
  EXPECT_TRUE(testing::CompareMatrices(L.ToL(L.ToM(Eigen::Vector3d(5, -7, 3))),
                                       Eigen::Vector3d(5, -7, 3), 1e-8));
}

TEST(Moon, RotationAboutZ) {
  const double day_s = 2.0 * kPi / MoonConstants::kRotationRate_radps;
  EXPECT_TRUE(testing::CompareMatrices(CalcRotationIM(day_s), Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(WrapLongitude(3.5 * kPi), -0.5 * kPi, 1e-15);
  EXPECT_NEAR(WrapLongitude(kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapLongitude(-kPi), kPi, 1e-15);
}

}  // namespace
}  // namespace trnsim

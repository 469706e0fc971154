#include "env/sun.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "core/frames.h"
#include "env/moon.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::CompareMatrices;

constexpr double kAngleTol_rad = 1e-12;

TEST(Sun, AzElRoundTrip) {
  for (double lat_deg : {-89.0, -30.0, 0.0, 26.1, 88.5}) {
    for (double lon_deg : {-170.0, 0.0, 3.6, 120.0}) {
      const LandingFrame site(lat_deg * kDegToRad, lon_deg * kDegToRad);
      for (double az_deg : {0.0, 45.0, 90.0, 181.0, 359.0}) {
        for (double el_deg : {-20.0, 0.0, 10.0, 60.0, 89.0}) {
          const Eigen::Vector3d u =
              CalcSunDirectionFromAzEl(site, az_deg * kDegToRad, el_deg * kDegToRad);
          EXPECT_NEAR(u.norm(), 1.0, 1e-15);
          const SunAzEl back = CalcSunAzEl(site, u);
          EXPECT_NEAR(back.elevation_rad, el_deg * kDegToRad, kAngleTol_rad);
          EXPECT_GE(back.azimuth_rad, 0.0);
          EXPECT_LT(back.azimuth_rad, 2.0 * kPi);
          EXPECT_NEAR(std::remainder(back.azimuth_rad - az_deg * kDegToRad, 2.0 * kPi), 0.0, 1e-11);
        }
      }
    }
  }
}

TEST(Sun, ElevationNinetyIsLocalUpAndAzimuthsPointNorthAndEast) {
  const LandingFrame site(26.1 * kDegToRad, 3.6 * kDegToRad);
  const Eigen::Vector3d up = site.R_ML().col(2);
  EXPECT_TRUE(CompareMatrices(CalcSunDirectionFromAzEl(site, 1.234, kPi / 2), up, 1e-15));
  EXPECT_TRUE(CompareMatrices(CalcSunDirectionFromAzEl(site, 0.0, 0.0), site.R_ML().col(1), 1e-15));
  EXPECT_TRUE(
      CompareMatrices(CalcSunDirectionFromAzEl(site, kPi / 2, 0.0), site.R_ML().col(0), 1e-15));
  // Up is the ellipsoid normal, which has a positive z component in the north.
  EXPECT_GT(up.z(), 0.4);
  EXPECT_NEAR(CalcSunAzEl(site, up).elevation_rad, kPi / 2, 1e-12);
}

TEST(Sun, JulianDateAndUtcParsing) {
  EXPECT_DOUBLE_EQ(CalcJulianDate(ParseUtc("2000-01-01T12:00:00Z")), 2451545.0);
  EXPECT_DOUBLE_EQ(CalcJulianDate(ParseUtc("1999-12-31")), 2451543.5);
  EXPECT_DOUBLE_EQ(CalcJulianDate(ParseUtc("2026-12-12T06:00")), 2461386.75);
  EXPECT_DOUBLE_EQ(ParseUtc("2024-04-08 18:21:30.5").second, 30.5);
  EXPECT_THROW(ParseUtc("2024-13-01"), ConfigError);
  EXPECT_THROW(ParseUtc("yesterday"), ConfigError);
  EXPECT_THROW(ParseUtc("2024-01-01T25:00"), ConfigError);
  EXPECT_THROW(ParseUtc("2024-01-01T10:00:xx"), ConfigError);
}

TEST(Sun, EphemerisDirectionIsUnitAndSubSolarLatitudeStaysNearTheEquator) {
  double max_abs_lat_deg = 0.0;
  for (int day = 0; day < 366; day += 3) {
    UtcDateTime t = ParseUtc("2026-01-01T00:00:00Z");
    t.second = day * 86400.0;  // the Julian date is linear in the seconds field
    EXPECT_NEAR(CalcJulianDate(t), 2461041.5 + day, 1e-9);
    const Eigen::Vector3d u = CalcSunDirectionM(t);
    EXPECT_NEAR(u.norm(), 1.0, 1e-14);
    max_abs_lat_deg = std::max(max_abs_lat_deg, std::abs(CalcSubSolarPoint(u).lat_rad) * kRadToDeg);
  }
  // The lunar equator is inclined 1.54 deg to the ecliptic.
  EXPECT_LT(max_abs_lat_deg, 1.6);
  EXPECT_GT(max_abs_lat_deg, 1.2);  // and the seasons do show
}

TEST(Sun, SubSolarLongitudeMovesWestAbout12Point19DegPerDay) {
  UtcDateTime t = ParseUtc("2026-12-12T00:00:00Z");
  for (int day = 0; day < 30; ++day) {
    UtcDateTime a = t;
    UtcDateTime b = t;
    a.second = day * 86400.0;
    b.second = (day + 1) * 86400.0;
    const double lon_a = CalcSubSolarPoint(CalcSunDirectionM(a)).lon_rad;
    const double lon_b = CalcSubSolarPoint(CalcSunDirectionM(b)).lon_rad;
    const double moved_deg = WrapLongitude(lon_b - lon_a) * kRadToDeg;
    EXPECT_NEAR(moved_deg, -12.1907, 0.15) << "day " << day;
  }
}

TEST(Sun, EclipsesPutTheSubSolarPointOnTheFarAndNearSide) {
  // Total solar eclipse 2024-04-08 (new Moon, 18:21 UTC): the Sun is behind
  // the Moon as seen from Earth, over the far side; total lunar eclipse
  // 2025-03-14 (full Moon, 06:58 UTC): the Sun is behind the Earth, over the
  // near side. Libration allows +-8 deg in longitude.
  const SubSolarPoint new_moon = CalcSubSolarPoint(CalcSunDirectionM(ParseUtc("2024-04-08T18:21")));
  EXPECT_NEAR(std::abs(new_moon.lon_rad) * kRadToDeg, 180.0, 9.0);
  EXPECT_NEAR(new_moon.lat_rad * kRadToDeg, 0.0, 1.6);
  const SubSolarPoint full_moon =
      CalcSubSolarPoint(CalcSunDirectionM(ParseUtc("2025-03-14T06:58")));
  EXPECT_NEAR(full_moon.lon_rad * kRadToDeg, 0.0, 9.0);
  // The Earth, seen from the Moon, and the Sun are then within ~1.5 deg.
  const double jd = CalcJulianDate(ParseUtc("2025-03-14T06:58"));
  const Eigen::Vector3d moon_to_earth_J = -CalcMoonPositionGeocentric_J(jd);
  const Eigen::Vector3d moon_to_sun_J =
      CalcSunPositionGeocentric_J(jd) - CalcMoonPositionGeocentric_J(jd);
  EXPECT_LT(std::acos(moon_to_earth_J.normalized().dot(moon_to_sun_J.normalized())) * kRadToDeg,
            1.5);
  EXPECT_NEAR(CalcMoonPositionGeocentric_J(jd).norm(), 3.85e8, 0.25e8);
  EXPECT_NEAR(CalcSunPositionGeocentric_J(jd).norm(), 1.487e11, 0.03e11);
}

}  // namespace
}  // namespace trnsim

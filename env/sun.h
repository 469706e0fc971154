#pragma once
// Sun direction in the Moon-fixed frame M.
//
// Two ways: (a) from azimuth/elevation at a site (a scenario that fixes the
// lighting), (b) from a UTC date with a low-precision analytic ephemeris
// (Astronomical Almanac low-precision Sun and Moon, ~0.01-0.1 deg) and the
// IAU lunar orientation (only the nodal periodic terms, ~0.1 deg). Azimuth is
// measured from North towards East at the site, elevation above the local
// horizontal plane (the plane normal to the ellipsoid normal, L's x-y plane).

#include <Eigen/Core>

#include <string>

#include "env/moon.h"

namespace trnsim {

struct SunAzEl {
  double azimuth_rad = 0.0;    ///< from North towards East, in [0, 2 pi)
  double elevation_rad = 0.0;  ///< above the local horizontal, in [-pi/2, pi/2]
};

/// Unit vector towards the Sun, in M, for azimuth/elevation at `site`.
Eigen::Vector3d CalcSunDirectionFromAzEl(const LandingFrame& site, double azimuth_rad,
                                         double elevation_rad);
/// Azimuth/elevation at `site` of the direction u_M (any length > 0), in M.
SunAzEl CalcSunAzEl(const LandingFrame& site, const Eigen::Vector3d& u_M);

/// A UTC calendar date and time (Gregorian).
struct UtcDateTime {
  int year = 2000;
  int month = 1;  ///< 1..12
  int day = 1;    ///< 1..31
  int hour = 12;
  int minute = 0;
  double second = 0.0;
};
/// Parses "YYYY-MM-DD", "YYYY-MM-DDTHH:MM[:SS[.s]][Z]" (or a blank for 'T').
/// Throws ConfigError (key `key`) naming what is wrong.
UtcDateTime ParseUtc(const std::string& text, const std::string& key = "utc");
/// Julian date of a UTC date/time (UTC used as TDB: 69 s is far below this model's accuracy).
double CalcJulianDate(const UtcDateTime& utc);

/// R_JM: the IAU (WGCCRE 2009) mean orientation of the Moon, body-fixed M to
/// ICRF/J2000 equatorial J, at Julian date jd: pole RA 269.9949 + 0.0031 T,
/// Dec 66.5392 + 0.0130 T, prime meridian W = 38.3213 + 13.17635815 d, plus
/// the two nodal terms (E1, E2) that carry the 1.54 deg tilt of the lunar
/// equator to the ecliptic; the smaller periodic terms E3..E13 (< 0.07 deg
/// each) are ignored. Without E1 the pole would sit on the ecliptic pole.
Eigen::Matrix3d CalcMoonOrientationJM(double jd);
/// Geocentric Sun and Moon positions [m] in J2000 equatorial coordinates
/// (AA low-precision formulas, precessed from the equinox of date).
Eigen::Vector3d CalcSunPositionGeocentric_J(double jd);
Eigen::Vector3d CalcMoonPositionGeocentric_J(double jd);
/// Unit vector from the Moon's centre towards the Sun, in M, at `utc`.
Eigen::Vector3d CalcSunDirectionM(const UtcDateTime& utc);

/// Sub-solar point (latitude, longitude on the sphere, radians) of a direction in M.
struct SubSolarPoint {
  double lat_rad = 0.0;
  double lon_rad = 0.0;
};
SubSolarPoint CalcSubSolarPoint(const Eigen::Vector3d& u_M);

}  // namespace trnsim

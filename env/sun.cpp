#include "env/sun.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/errors.h"
#include "core/frames.h"

// Formulas: Astronomical Almanac, section C ("low precision formulas for the
// Sun", ~0.01 deg 1950-2050) and section D ("low precision formulae for the
// Moon", ~0.3 deg in longitude, ~0.2 deg in latitude, which as parallax from
// 1 AU is < 0.001 deg in the Sun direction); IAU WGCCRE (Archinal et al. 2011,
// Celest. Mech. Dyn. Astr. 109:101) for the lunar orientation. No library in
// Debian offers an ephemeris this small (SPICE needs kernels), hence here.

namespace trnsim {
namespace {

constexpr double kAu_m = 1.495978707e11;
constexpr double kEarthRadius_m = 6378140.0;  // the AA lunar parallax is relative to it
constexpr double kObliquityJ2000_deg = 23.439291;
constexpr double kJ2000 = 2451545.0;
// General precession in longitude, 5029.0966"/century (IAU 2006), to refer
// longitudes of date back to the J2000 equinox.
constexpr double kPrecession_degpcy = 5029.0966 / 3600.0;

double SinDeg(double x) { return std::sin(x * kDegToRad); }
double CosDeg(double x) { return std::cos(x * kDegToRad); }

// Ecliptic (J2000) longitude/latitude and distance to equatorial J2000.
Eigen::Vector3d EclipticToEquatorial(double lon_deg, double lat_deg, double dist_m) {
  const Eigen::Vector3d ecl(dist_m * CosDeg(lat_deg) * CosDeg(lon_deg),
                            dist_m * CosDeg(lat_deg) * SinDeg(lon_deg), dist_m * SinDeg(lat_deg));
  return RotX(kObliquityJ2000_deg * kDegToRad) * ecl;
}

}  // namespace

Eigen::Vector3d CalcSunDirectionFromAzEl(const LandingFrame& site, double azimuth_rad,
                                         double elevation_rad) {
  const double ce = std::cos(elevation_rad);
  const Eigen::Vector3d u_L(ce * std::sin(azimuth_rad), ce * std::cos(azimuth_rad),
                            std::sin(elevation_rad));
  return (site.R_ML() * u_L).normalized();
}

SunAzEl CalcSunAzEl(const LandingFrame& site, const Eigen::Vector3d& u_M) {
  const Eigen::Vector3d u_L = (site.R_ML().transpose() * u_M).normalized();
  SunAzEl out;
  out.elevation_rad = std::asin(std::clamp(u_L.z(), -1.0, 1.0));
  double az = std::atan2(u_L.x(), u_L.y());
  if (az < 0.0) az += 2.0 * kPi;
  if (az >= 2.0 * kPi) az -= 2.0 * kPi;
  out.azimuth_rad = az;
  return out;
}

UtcDateTime ParseUtc(const std::string& text, const std::string& key) {
  UtcDateTime t;
  t.hour = 0;
  char sep = 0;
  int consumed = 0;
  const int got = std::sscanf(text.c_str(), "%d-%d-%d%n", &t.year, &t.month, &t.day, &consumed);
  if (got != 3) {
    throw ConfigError("", 0, key,
                      fmt::format("'{}' is not a UTC date YYYY-MM-DD[THH:MM[:SS]]", text));
  }
  std::string rest = text.substr(static_cast<std::size_t>(consumed));
  if (!rest.empty() && rest != "Z") {
    sep = rest[0];
    if (sep != 'T' && sep != ' ') {
      throw ConfigError("", 0, key, fmt::format("'{}': expected 'T' after the date", text));
    }
    rest = rest.substr(1);
    if (!rest.empty() && rest.back() == 'Z') rest.pop_back();
    int n = 0;
    double sec = 0.0;
    const int k = std::sscanf(rest.c_str(), "%d:%d%n", &t.hour, &t.minute, &n);
    if (k != 2) throw ConfigError("", 0, key, fmt::format("'{}': bad time of day", text));
    std::string tail = rest.substr(static_cast<std::size_t>(n));
    if (!tail.empty()) {
      int m = 0;
      if (std::sscanf(tail.c_str(), ":%lf%n", &sec, &m) != 1 ||
          m != static_cast<int>(tail.size())) {
        throw ConfigError("", 0, key, fmt::format("'{}': bad seconds", text));
      }
    }
    t.second = sec;
  }
  static constexpr int kDays[] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (t.month < 1 || t.month > 12 || t.day < 1 || t.day > kDays[t.month - 1] || t.hour < 0 ||
      t.hour > 23 || t.minute < 0 || t.minute > 59 || t.second < 0.0 || t.second >= 61.0 ||
      t.year < 1900 || t.year > 2100) {
    throw ConfigError(
        "", 0, key,
        fmt::format("'{}' is out of range (years 1900-2100, a valid day and time)", text));
  }
  return t;
}

double CalcJulianDate(const UtcDateTime& utc) {
  // Fliegel & Van Flandern (1968) day number, valid for any Gregorian date.
  const int a = (14 - utc.month) / 12;
  const int y = utc.year + 4800 - a;
  const int m = utc.month + 12 * a - 3;
  const long jdn = utc.day + (153 * m + 2) / 5 + 365L * y + y / 4 - y / 100 + y / 400 - 32045;
  return static_cast<double>(jdn) - 0.5 +
         (utc.hour + (utc.minute + utc.second / 60.0) / 60.0) / 24.0;
}

Eigen::Matrix3d CalcMoonOrientationJM(double jd) {
  const double d = jd - kJ2000;
  const double T = d / 36525.0;
  // E1, E2: the node of the lunar orbit and its double. Their terms carry the
  // 18.6-year precession of the lunar pole about the ecliptic pole (1.54 deg
  // obliquity of the lunar equator), so they are kept; E3..E13 (< 0.07 deg) are not.
  const double E1 = 125.045 - 0.0529921 * d;
  const double E2 = 250.089 - 0.1059842 * d;
  const double ra0 = 269.9949 + 0.0031 * T - 3.8787 * SinDeg(E1) - 0.1204 * SinDeg(E2);
  const double dec0 = 66.5392 + 0.0130 * T + 1.5419 * CosDeg(E1) + 0.0239 * CosDeg(E2);
  const double W = std::fmod(38.3213 + 13.17635815 * d - 1.4e-12 * d * d, 360.0) +
                   3.5610 * SinDeg(E1) + 0.1208 * SinDeg(E2);
  // IAU convention: R_JM = Rz(ra0 + 90) Rx(90 - dec0) Rz(W).
  return RotZ((ra0 + 90.0) * kDegToRad) * RotX((90.0 - dec0) * kDegToRad) * RotZ(W * kDegToRad);
}

Eigen::Vector3d CalcSunPositionGeocentric_J(double jd) {
  const double n = jd - kJ2000;
  const double L = 280.460 + 0.9856474 * n;
  const double g = 357.528 + 0.9856003 * n;
  const double lon_date = L + 1.915 * SinDeg(g) + 0.020 * SinDeg(2.0 * g);
  const double R_au = 1.00014 - 0.01671 * CosDeg(g) - 0.00014 * CosDeg(2.0 * g);
  const double lon_j2000 = lon_date - kPrecession_degpcy * n / 36525.0;
  return EclipticToEquatorial(lon_j2000, 0.0, R_au * kAu_m);
}

Eigen::Vector3d CalcMoonPositionGeocentric_J(double jd) {
  const double T = (jd - kJ2000) / 36525.0;
  const double lon = 218.32 + 481267.881 * T + 6.29 * SinDeg(135.0 + 477198.87 * T) -
                     1.27 * SinDeg(259.3 - 413335.36 * T) + 0.66 * SinDeg(235.7 + 890534.22 * T) +
                     0.21 * SinDeg(269.9 + 954397.74 * T) - 0.19 * SinDeg(357.5 + 35999.05 * T) -
                     0.11 * SinDeg(186.5 + 966404.03 * T);
  const double lat = 5.13 * SinDeg(93.3 + 483202.02 * T) + 0.28 * SinDeg(228.2 + 960400.89 * T) -
                     0.28 * SinDeg(318.3 + 6003.15 * T) - 0.17 * SinDeg(217.6 - 407332.21 * T);
  const double parallax =
      0.9508 + 0.0518 * CosDeg(135.0 + 477198.87 * T) + 0.0095 * CosDeg(259.3 - 413335.36 * T) +
      0.0078 * CosDeg(235.7 + 890534.22 * T) + 0.0028 * CosDeg(269.9 + 954397.74 * T);
  const double dist_m = kEarthRadius_m / SinDeg(parallax);
  return EclipticToEquatorial(lon - kPrecession_degpcy * T, lat, dist_m);
}

Eigen::Vector3d CalcSunDirectionM(const UtcDateTime& utc) {
  const double jd = CalcJulianDate(utc);
  const Eigen::Vector3d moon_to_sun_J =
      CalcSunPositionGeocentric_J(jd) - CalcMoonPositionGeocentric_J(jd);
  return (CalcMoonOrientationJM(jd).transpose() * moon_to_sun_J).normalized();
}

SubSolarPoint CalcSubSolarPoint(const Eigen::Vector3d& u_M) {
  const Eigen::Vector3d u = u_M.normalized();
  return {std::asin(std::clamp(u.z(), -1.0, 1.0)), std::atan2(u.y(), u.x())};
}

}  // namespace trnsim

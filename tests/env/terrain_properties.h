#pragma once
// Property checks that hold for every TerrainSource (as Ceres checks every
// manifold): inside coverage heights are finite, normals are unit vectors
// pointing up, and the normal matches central finite differences of the height.

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <functional>

#include "core/rng.h"
#include "env/terrain.h"

namespace trnsim::testing {

/// Step [m] of the finite differences at (lat, lon); default resolution_m().
using StepFn = std::function<double(double lat_rad, double lon_rad)>;

inline ::testing::AssertionResult CheckTerrainProperties(const TerrainSource& t, int samples,
                                                         const StepFn& step_fn = {},
                                                         double angle_tol_rad = 1e-6) {
  constexpr double kUnitTol = 1e-12;
  Rng rng(Fnv1a64(t.description()));
  const GeoBox b = t.bounds();
  const Ellipsoid& e = Ellipsoid::Moon();
  double lon_span = b.lon_max_rad - b.lon_min_rad;
  if (lon_span <= 0) lon_span += 2 * kPi;
  int checked = 0;
  for (int i = 0; i < samples; ++i) {
    const double lat = rng.Uniform(b.lat_min_rad, b.lat_max_rad);
    const double lon = WrapLongitude(b.lon_min_rad + rng.Uniform() * lon_span);
    if (!t.Covers(lat, lon)) continue;
    const double h = t.CalcHeight(lat, lon);
    if (!std::isfinite(h)) {
      return ::testing::AssertionFailure()
             << t.description() << ": non-finite height at (" << lat << ", " << lon << ")";
    }
    const Eigen::Vector3d n = t.CalcNormalEnu(lat, lon);
    if (!n.allFinite() || std::abs(n.norm() - 1.0) > kUnitTol || n.z() <= 0.0) {
      return ::testing::AssertionFailure() << t.description() << ": bad normal " << n.transpose()
                                           << " at (" << lat << ", " << lon << ")";
    }
    if (std::abs(lat) > 85.0 * kDegToRad) continue;  // differences are ill-conditioned there
    const double ds = step_fn ? step_fn(lat, lon) : t.resolution_m();
    const double r = e.CalcSurfaceRadius(lat);
    const double dlat = ds / r, dlon = ds / (r * std::cos(lat));
    const double hE = t.CalcHeight(lat, lon + dlon), hW = t.CalcHeight(lat, lon - dlon);
    const double hN = t.CalcHeight(lat + dlat, lon), hS = t.CalcHeight(lat - dlat, lon);
    if (!std::isfinite(hE + hW + hN + hS)) continue;  // at a coverage edge
    const Eigen::Vector3d fd =
        Eigen::Vector3d(-(hE - hW) / (2 * ds), -(hN - hS) / (2 * ds), 1.0).normalized();
    const double angle = std::acos(std::clamp(fd.dot(n), -1.0, 1.0));
    if (angle > angle_tol_rad) {
      return ::testing::AssertionFailure()
             << t.description() << ": normal " << n.transpose()
             << " differs from finite differences " << fd.transpose() << " by " << angle << " rad";
    }
    ++checked;
  }
  if (checked < samples / 4) {
    return ::testing::AssertionFailure() << t.description() << ": only " << checked << " of "
                                         << samples << " samples could be checked";
  }
  return ::testing::AssertionSuccess();
}

}  // namespace trnsim::testing

#pragma once
// A plane in M under an Embree scene, for the LIDAR sensor tests.

#include <memory>

#include "render/embree_scene.h"
#include "tests/render/lidar_terrain_doubles.h"

namespace trnsim::testing {

struct PlaneScene {
  LandingFrame L;
  Eigen::Vector3d n_M;  // plane normal
  Eigen::Vector3d q_M;  // a point on the plane
  std::unique_ptr<PlaneTerrainM> plane;
  std::unique_ptr<EmbreeScene> scene;
};

/// A plane through the site of L, tilted by tilt_rad about L's north axis
/// (normal (sin t, 0, cos t) in L), covering +-half_rad around the site.
inline PlaneScene MakePlaneScene(double lat, double lon, double tilt_rad, double half_rad = 0.002,
                                 double res_m = 20.0) {
  PlaneScene p{LandingFrame(lat, lon), {}, {}, nullptr, nullptr};
  p.n_M = p.L.R_ML() * Eigen::Vector3d(std::sin(tilt_rad), 0, std::cos(tilt_rad));
  p.q_M = p.L.p_ML_M();
  p.plane = std::make_unique<PlaneTerrainM>(
      p.n_M, p.q_M, GeoBox{lat - half_rad, lat + half_rad, lon - half_rad, lon + half_rad, false},
      res_m);
  p.scene = std::make_unique<EmbreeScene>(*p.plane, PlanSceneLayers(*p.plane, p.L, {}));
  return p;
}

/// X_MS for a sensor at p_LS_L looking straight down (S z = -Up, S x = East).
inline Pose NadirPose(const LandingFrame& L, const Eigen::Vector3d& p_LS_L) {
  Eigen::Matrix3d R_LS;
  R_LS << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  return MakePose(L.R_ML() * R_LS, L.ToM(p_LS_L));
}

}  // namespace trnsim::testing

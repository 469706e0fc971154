#pragma once
// Ray queries against the terrain, independent of the backend: the Embree
// scene (render/embree_scene.h) and the reference ray-march over a
// TerrainSource (render/ray_march.h) both implement RayCaster. Sensors hold a
// `const RayCaster&` and never see Embree types.

#include <Eigen/Core>

#include <limits>
#include <vector>

namespace trnsim {

/// Result of one ray. A miss is a value (hit == false), never an exception.
struct RayHit {
  bool hit = false;
  double range_m = std::numeric_limits<double>::quiet_NaN();  ///< along the unit direction
  Eigen::Vector3d p_MQ_M = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d normal_M = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int layer = -1;                                            ///< terrain layer id, -1 if unknown
  double albedo = std::numeric_limits<double>::quiet_NaN();  ///< NaN when the source has none
};

/// A ray in the Moon-fixed frame M.
struct Ray {
  Eigen::Vector3d origin_M = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir_M = Eigen::Vector3d::UnitZ();  ///< unit length
  double max_range_m = std::numeric_limits<double>::infinity();
};

class RayCaster {
 public:
  virtual ~RayCaster() = default;
  /// First intersection of the ray with the terrain surface.
  virtual RayHit CastRay(const Ray& ray) const = 0;
  /// Many rays (backends may use packets/streams); hits->size() becomes rays.size().
  virtual void CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits) const {
    hits->resize(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) (*hits)[i] = CastRay(rays[i]);
  }
};

}  // namespace trnsim

#pragma once
// Ray queries against the terrain, independent of the backend: the Embree
// scene (render/embree_scene.h) and the reference ray-march over a
// TerrainSource (render/ray_march.h) both implement RayCaster. Sensors hold a
// `const RayCaster&` and never see Embree types.

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace trnsim {

/// Result of one ray. A miss is a value (hit == false), never an exception.
struct RayHit {
  bool hit = false;
  double range_m = std::numeric_limits<double>::quiet_NaN();  ///< along the unit direction
  Eigen::Vector3d p_MQ_M = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d normal_M = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// The smooth normal a mesh renderer shades with (the posts' normals,
  /// interpolated at the hit); NaN unless asked for (NormalDetail::kShading)
  /// from a backend that has posts. Use normal_M where it is NaN.
  Eigen::Vector3d shading_normal_M =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int layer = -1;                                            ///< terrain layer id, -1 if unknown
  double albedo = std::numeric_limits<double>::quiet_NaN();  ///< NaN when the source has none
};

/// A ray in the Moon-fixed frame M.
struct Ray {
  Eigen::Vector3d origin_M = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir_M = Eigen::Vector3d::UnitZ();  ///< unit length
  double max_range_m = std::numeric_limits<double>::infinity();
};

/// What a batch of hits carries besides range, point and geometric normal.
enum class NormalDetail { kGeometric, kShading };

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
  /// Many rays on the calling thread only (a renderer's worker threads call
  /// this on their own tiles); backends cast coherent runs of 16 as packets,
  /// so neighbouring rays should be adjacent. hits.size() == rays.size().
  /// kShading also fills RayHit::shading_normal_M where the backend can.
  virtual void CastRayBatch(std::span<const Ray> rays, std::span<RayHit> hits,
                            NormalDetail /*detail*/) const {
    for (size_t i = 0; i < rays.size(); ++i) hits[i] = CastRay(rays[i]);
  }
  /// Shadow queries on the calling thread: occluded[i] = 1 when rays[i] hits
  /// the terrain within its max_range_m, else 0 (no hit point is computed).
  /// occluded.size() == rays.size().
  virtual void CalcOccludedBatch(std::span<const Ray> rays, std::span<uint8_t> occluded) const {
    for (size_t i = 0; i < rays.size(); ++i) occluded[i] = CastRay(rays[i]).hit ? 1 : 0;
  }
};

}  // namespace trnsim

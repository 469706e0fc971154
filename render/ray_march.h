#pragma once
// Reference ray caster: marches a ray through the height field of a
// TerrainSource (no acceleration structure). Used by the sensors until the
// Embree scene (render/embree_scene.h) replaces it, and as the ground truth the
// Embree backend is tested against.
//
// Along the ray the marcher evaluates the height above terrain
//   f(s) = geodetic altitude(origin + s dir) - terrain height(lat, lon),
// the definition of REFERENCE.md. Steps are adaptive: far from the surface a
// step is a fraction of f (a ray cannot hit the surface before it has
// descended by f, so for a ray at angle theta below the local horizontal the
// step f / sin(theta) is safe over smooth terrain; we take step_fraction * f so
// that terrain slopes do not make us step over a ridge), bounded below by a
// fraction of the terrain's resolution near the surface. The first sign change
// of f is bracketed and refined by a safeguarded secant (Illinois) iteration,
// falling back to bisection, to < 1 mm along the ray.
//
// Rotation convention: see core/frames.h (R_AB maps B-coordinates to A).

#include "env/terrain.h"
#include "render/ray_caster.h"

namespace trnsim {

struct RayMarchConfig {
  /// Step = step_fraction * (height above terrain) while far from the surface.
  double step_fraction = 0.5;
  /// Smallest step, as a fraction of TerrainSource::resolution_m().
  double min_step_resolution_fraction = 0.25;
  /// Largest step [m] (keeps grazing rays from skipping terrain features).
  double max_step_m = 2000.0;
  /// Convergence tolerance of the crossing along the ray [m].
  double tolerance_m = 1e-4;
  /// A ray that climbs above this height above the ellipsoid while moving
  /// away from the Moon is a miss.
  double ceiling_altitude_m = 50000.0;
  /// Hard cap on march steps (a safety net; misses are values, not errors).
  int max_steps = 200000;
  /// > 0: while marching, heights come from TerrainSource::CalcHeightAt at
  /// a post spacing of lod_fraction * (the last height above terrain), so a
  /// ray far from the surface does not pay for detail at every scale (worlds
  /// of env/world_detail.h); the crossing is bracketed and refined on the
  /// full surface (CalcHeight). 0: CalcHeight throughout.
  double lod_fraction = 0.0;
  /// > 0 (with lod_fraction): the crossing is solved on posts footprint_rad
  /// * range apart (a beam of that divergence sees the surface averaged over
  /// its footprint, not the finest posts under its axis).
  double footprint_rad = 0.0;
};

class TerrainRayMarcher : public RayCaster {
 public:
  /// `terrain` must outlive the marcher.
  explicit TerrainRayMarcher(const TerrainSource& terrain, RayMarchConfig config = {});

  RayHit CastRay(const Ray& ray) const override;

  /// Height above terrain of a point in M (NaN outside the terrain's coverage).
  double CalcHeightAboveTerrain(const Eigen::Vector3d& p_MQ_M) const;

  const RayMarchConfig& config() const { return config_; }
  const TerrainSource& terrain() const { return terrain_; }

 private:
  const TerrainSource& terrain_;
  RayMarchConfig config_;
};

}  // namespace trnsim

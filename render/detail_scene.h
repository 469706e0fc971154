#pragma once
// Terrain detail where a sensor looks: a ray caster made of small Embree
// scenes of local layers ("rings") under one frame's footprint, at the post
// spacing that frame needs, inside an outer caster that covers everything
// else (the run's Embree scene of the whole terrain stack).
//
// A world with procedural detail at every scale (env/world_detail.h) cannot be
// held as one raster at fine posts: a 10 cm grid over the descent track would
// take tens of GB. The run's scene holds the stack at coarse posts; each
// imaging sensor owns a DetailScene that it prepares before each frame with
// the footprint it will see and the spacing it needs (<= half its ground
// sample distance). Ring 0 covers the footprint at the spacing asked; each
// outer ring is ring_ratio times coarser and width_ratio times wider, and
// serves the frame's edges and the shadows cast from kilometres away. Each
// ring is its own scene, sampled through TerrainSource::CalcHeightAt (so it
// holds the detail its posts can carry, from the world's tile cache).
//
// Reuse. Prepare() keeps ring 0 while the footprint stays inside it and its
// spacing is fine enough and not more than twice too fine; otherwise it
// rebuilds ring 0 over the footprint. An outer ring is kept across ring 0's
// rebuilds while it still covers the new inner ring and half the width asked
// of it about the footprint, with a spacing within a factor of two of the one
// asked (either way): during a descent the footprint moves and shrinks every
// frame, and the outer rings, whose posts are two thirds of the work, are
// rebuilt every few frames instead.
//
// Composition. Each ring's coverage is a vertical prism over a square in its
// own landing frame L (the square inscribed in its lat/lon box). A ray is cast
// on ring 0 over its whole length, and the parts of it outside ring 0's prism
// (before it enters, after it leaves) on ring 1 in the same way, and so on;
// the parts outside the outermost ring's prism go to the outer caster. The
// nearest hit wins, and a shadow ray is occluded when any part is. A coarse
// surface under a finer ring's prism, which may lie above the fine one, is
// never seen. Where two surfaces meet at a prism's side they differ by the
// detail the coarse posts leave out.
//
// Rotation convention: core/frames.h (R_AB maps B-coordinates to A).

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "env/moon.h"
#include "env/terrain.h"
#include "render/embree_scene.h"
#include "render/ray_caster.h"

namespace trnsim {

struct DetailSceneConfig {
  /// Rings (>= 1): ring 0 under the footprint, each next one ring_ratio
  /// times coarser and width_ratio times wider (three: shadows at a sun 2 deg
  /// up come from kilometres away). A width_ratio of 4 gives each outer ring
  /// a quarter of ring 0's posts: frames over warm tiles take half the time,
  /// over cold ones two thirds (`bench_camera BM_WorldFrame`).
  int rings = 3;
  double ring_ratio = 8.0;
  double width_ratio = 8.0;
  /// Ring 0's half width over the footprint's (room for the frame's edges,
  /// its PSF and the shadows of what stands just outside).
  double margin = 1.15;
  /// Posts of one ring at most; a footprint that needs more gets coarser
  /// posts (logged once).
  int64_t max_posts_per_ring = 3'000'000;
  /// Embree settings of the rings' scene (num_threads, surface).
  EmbreeSceneConfig scene;
};

/// What one frame sees: a square footprint on the ground and the post
/// spacing it needs there.
struct DetailView {
  double lat_rad = 0.0;  ///< centre of the footprint
  double lon_rad = 0.0;
  double half_width_m = 0.0;  ///< half the side of the footprint's square
  double spacing_m = 0.0;     ///< post spacing the frame needs at the centre
};

struct DetailSceneStats {
  int builds = 0;                  ///< Prepare() calls that rebuilt ring 0
  int reuses = 0;                  ///< Prepare() calls served by the current rings
  int outer_builds = 0;            ///< outer rings built (all rings > 0 together)
  int outer_reuses = 0;            ///< outer rings kept across a rebuild of ring 0
  double build_time_s = 0.0;       ///< all builds together (sampling + BVH)
  double last_build_time_s = 0.0;  ///< the latest build
  int64_t posts = 0;               ///< posts of the current rings, all together
  int64_t posts_built = 0;         ///< posts sampled by all builds together
  double spacing_m = 0.0;          ///< ring 0's spacing now
  double half_width_m = 0.0;       ///< ring 0's half width now
  int coarsened = 0;               ///< builds whose spacing was coarsened to fit max_posts
};

class DetailScene final : public RayCaster {
 public:
  /// `terrain` and `outer` must outlive the scene; `outer` covers the whole
  /// terrain (its surface under the rings is never used).
  DetailScene(const TerrainSource& terrain, const RayCaster& outer, DetailSceneConfig config = {});
  ~DetailScene() override;
  DetailScene(const DetailScene&) = delete;
  DetailScene& operator=(const DetailScene&) = delete;

  /// Makes the rings serve `view` (see the file comment); returns true when
  /// it rebuilt them. Before the first call every ray goes to `outer`.
  bool Prepare(const DetailView& view);

  RayHit CastRay(const Ray& ray) const override;
  void CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits) const override;
  void CastRayBatch(std::span<const Ray> rays, std::span<RayHit> hits,
                    NormalDetail detail) const override;
  void CalcOccludedBatch(std::span<const Ray> rays, std::span<uint8_t> occluded) const override;

  const DetailSceneStats& stats() const { return stats_; }
  /// Ring 0 as built: its centre, half width and post spacing (all 0 before
  /// the first build).
  const DetailView& ring0() const { return ring0_; }
  /// The rings' layers now (coarse first); empty before the first Prepare().
  std::vector<SceneLayer> layers() const;
  /// Half width [m] of the outermost ring's square prism, in L about that
  /// ring's centre, inside which the rings replace the outer caster (0
  /// before the first Prepare()).
  double inner_half_width_m() const { return rings_.empty() ? 0.0 : rings_.back().inner_half_m; }

 private:
  // One ring: its scene, its frame and its prism.
  struct Ring {
    std::unique_ptr<EmbreeScene> scene;
    std::unique_ptr<LandingFrame> frame;  // L at the ring's centre
    double half_m = 0.0;                  // half width of its lat/lon box's square
    double spacing_m = 0.0;
    double inner_half_m = 0.0;  // its prism's half width in L
  };
  // [t_in, t_out] of the ray in ring k's prism (t_in > t_out: it never enters).
  void CalcPrismSpan(const Ring& ring, const Ray& ray, double* t_in, double* t_out) const;
  // Calls add(segment, offset along the ray) for each part of `r` outside
  // ring k's prism: the whole ray, or the part before it enters and the part
  // after it leaves, the latter up to range `end`.
  template <typename Add>
  void AddOuterSegments(const Ring& ring, const Ray& r, double end, const Add& add) const;
  // The composite from ring k outwards (k == rings_.size(): the outer caster).
  void CastFrom(size_t k, std::span<const Ray> rays, std::span<RayHit> hits,
                NormalDetail detail) const;
  void OccludedFrom(size_t k, std::span<const Ray> rays, std::span<uint8_t> occluded) const;
  Ring BuildRing(int k, double lat_rad, double lon_rad, double half_m, double spacing_m) const;

  const TerrainSource& terrain_;
  const RayCaster& outer_;
  DetailSceneConfig config_;
  std::vector<Ring> rings_;  // ring 0 (finest) first
  DetailSceneStats stats_;
  DetailView ring0_;
  bool warned_coarsened_ = false;
};

/// The view of a pinhole-like sensor at X_MS (boresight +z of S) with full
/// fields of view fov_x, fov_y [rad] over width x height pixels: the footprint
/// where its boresight meets `caster` (the vertical below it when it misses),
/// as a square holding the corners' rays at that range, and spacing = half
/// the ground sample distance there (never below `finest_m`). NaN fields when
/// the sensor sees no ground.
DetailView CalcSensorDetailView(const Eigen::Matrix3d& R_MS, const Eigen::Vector3d& p_MS_M,
                                double fov_x_rad, double fov_y_rad, int width_px, int height_px,
                                const RayCaster& caster, double finest_m);

}  // namespace trnsim

#pragma once
// Terrain detail where a sensor looks: a ray caster made of a small Embree
// scene of local layers ("rings") under one frame's footprint, at the post
// spacing that frame needs, inside an outer caster that covers everything
// else (the run's Embree scene of the whole terrain stack).
//
// A world with procedural detail at every scale (env/world_detail.h) cannot be
// held as one raster at fine posts: a 10 cm grid over the descent track would
// take tens of GB. The run's scene holds the stack at coarse posts; each
// imaging sensor owns a DetailScene that it prepares before each frame with
// the footprint it will see and the spacing it needs (<= half its ground
// sample distance). Prepare() keeps the rings when they still serve the view
// (the footprint inside the fine ring, the spacing fine enough and not more
// than twice too fine), and otherwise rebuilds them over the footprint: ring
// 0 at the spacing asked, each outer ring ring_ratio times coarser and
// width_ratio times wider,
// sampled through TerrainSource::CalcHeightAt (so each ring holds the detail
// its posts can carry, from the world's tile cache).
//
// Composition. The rings' coverage is a vertical prism over a square in the
// landing frame L at the view's centre (the square inscribed in the outermost
// ring's lat/lon box). A ray is cast on the rings over its whole length and on
// the outer caster over the parts outside the prism only (before it enters,
// after it leaves); the nearest hit wins, and a shadow ray is occluded when
// any part is. The coarse surface under the prism, which may lie above the
// fine one, is never seen. Where the two surfaces meet at the prism's side
// they differ by the detail the coarse posts leave out.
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
  int builds = 0;                  ///< ring scenes built
  int reuses = 0;                  ///< Prepare() calls served by the current rings
  double build_time_s = 0.0;       ///< all builds together (sampling + BVH)
  double last_build_time_s = 0.0;  ///< the latest build
  int64_t posts = 0;               ///< posts of the current rings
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
  /// Half width [m] of the square prism, in L about the view's centre, inside
  /// which the rings replace the outer caster (0 before the first Prepare()).
  double inner_half_width_m() const { return inner_half_m_; }

 private:
  // [t_in, t_out] of the ray in the prism (t_in > t_out: it never enters).
  void CalcPrismSpan(const Ray& ray, double* t_in, double* t_out) const;
  // Calls add(segment, offset along the ray) for each part of `r` outside the
  // prism: the whole ray, or the part before it enters and the part after it
  // leaves, the latter up to range `end`.
  template <typename Add>
  void AddOuterSegments(const Ray& r, double end, const Add& add) const;

  const TerrainSource& terrain_;
  const RayCaster& outer_;
  DetailSceneConfig config_;
  std::unique_ptr<EmbreeScene> rings_;
  std::unique_ptr<LandingFrame> frame_;  // L at the rings' centre
  double inner_half_m_ = 0.0;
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

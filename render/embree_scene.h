#pragma once
// Embree 3 ray-cast scene of the terrain, built once per run and reused.
//
// Geometry. The terrain is sampled at the posts of one or more latitude/
// longitude grids ("layers", coarse first, e.g. a global 0.25 deg base and
// finer local layers around the landing site). Each layer is cut into tiles of
// at most `tile_cells` x `tile_cells` cells; every tile is one Embree
// RTC_GEOMETRY_TYPE_GRID geometry (a grid of quads = triangle pairs; it builds
// ~5x faster and takes ~1/4 of the memory of the same triangles, see
// ../shared/REFERENCE.md). A finer layer cuts a hole in every coarser layer:
// coarse cells lying wholly inside a finer layer's coverage are not built, and
// an intersection filter on the coarse tiles that straddle the finer layer's
// edge rejects coarse hits inside it, so a ray from 100 km and a ray from 10 m
// both hit the finest surface available where they land. Cells with a no-data
// (NaN) post are holes: their hits are rejected by the same filter (a ray goes
// through; if nothing is behind it is a miss).
//
// Precision. Moon-fixed coordinates are ~1.7e6 m, where float spacing is
// 0.125 m. Embree works in floats, so its vertices and rays are expressed in a
// scene frame G: M's axes, origin o_G (by default the centre of the finest
// layer, on the surface); vertices are computed in double and only then
// cast to float. Embree's hit only locates the cell: the final range is solved
// in double on the surface of that cell ("refinement"):
//   - kBilinear: the surface every bilinear lat/lon raster defines,
//     h linear in latitude and in longitude inside a cell (env/geo_raster.h's
//     bilinear interpolation), intersected by Newton's method in (range, u, v).
//     Cells finer than `geodetic_patch_min_spacing_m` use the bilinear patch of
//     the four Cartesian corner points (it differs from the geodetic patch by
//     the cell's sagitta, < 0.1 mm there); coarser cells use the exact geodetic
//     patch (P = Cartesian(lat(v), lon(u), h(u, v))).
//   - kTriangles (default): the triangle Embree hit, re-intersected in double
//     (cells coarser than geodetic_patch_min_spacing_m still use the geodetic
//     patch: their triangles are chords sagging below the curved surface).
// Either way the result does not depend on float rounding (< 1e-6 m for rays
// that hit the modelled surface, wherever they start) except where Embree's
// float answer is provably within refine_tolerance_m (default 1 mm) already:
// then it is kept, which saves the refinement for most rays near o_G. If the Newton step leaves
// the cell it continues in the neighbour (up to a few hops).
//
// A miss is a value (RayHit::hit == false). Albedo is NaN (TerrainSource has
// no albedo). RayHit::layer is the SceneLayer::layer_id of the surface hit.
//
// Rotation convention: core/frames.h (R_AB maps B-coordinates to A).

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "env/geo_raster.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "render/ray_caster.h"

namespace trnsim {

enum class SurfaceModel { kBilinear, kTriangles };
std::string SurfaceModelToString(SurfaceModel model);
/// "bilinear" or "triangles"; throws ConfigError (key "surface") otherwise.
SurfaceModel StringToSurfaceModel(std::string_view name);

/// The view of one camera frame (`trnsim render` of a single pose): what an
/// EmbreeScene built for it needs to hold.
struct SceneViewCrop {
  Eigen::Vector3d p_MC_M = Eigen::Vector3d::Zero();    ///< camera centre
  Eigen::Matrix3d R_MC = Eigen::Matrix3d::Identity();  ///< camera axes (z the boresight)
  /// The field: x/z in [tan_x_min, tan_x_max], y/z in [tan_y_min, tan_y_max]
  /// in C for every ray of the frame.
  double tan_x_min = -1.0, tan_x_max = 1.0, tan_y_min = -1.0, tan_y_max = 1.0;
  /// Unit direction to the sun; zero: no shadow rays.
  Eigen::Vector3d to_sun_M = Eigen::Vector3d::Zero();
};

struct EmbreeSceneConfig {
  /// RTC_SCENE_FLAG_ROBUST: closes the cracks rays exactly through shared
  /// edges slip through (REFERENCE.md: 110 of 262,144), for 7-18 % speed.
  bool robust = true;
  /// Cells per tile side (one Embree grid geometry per tile); <= 32766.
  int tile_cells = 256;
  /// Default kTriangles: Embree's own surface, refined in double only where
  /// float rounding could exceed refine_tolerance_m; kBilinear matches the
  /// rasters' bilinear interpolation (and so the ray-march) exactly, for ~25 %
  /// more time per ray on rough terrain.
  SurfaceModel surface = SurfaceModel::kTriangles;
  /// Embree's float hit is kept when its error bound (4 float ulps of
  /// |o_G| + range over the cosine of incidence, plus a quarter of the cell's
  /// twist for kBilinear) is below this; 0 refines every hit.
  double refine_tolerance_m = 1e-3;
  /// Cells coarser than this use the exact geodetic patch in the refinement.
  double geodetic_patch_min_spacing_m = 50.0;
  /// Threads used by CastRays (1 = the calling thread only).
  int num_threads = 1;
  /// Upper bound on the posts of all layers together (memory guard).
  int64_t max_posts = 60'000'000;
  /// Log the build at debug level instead of info (scenes built per frame).
  bool quiet = false;
  /// When set, each layer is cut (before sampling for a DEM on its own
  /// raster's posts, found from the raster's heights; else after) to the rectangle of its
  /// posts that the view can see or that can shadow what it sees (decided on
  /// blocks of 32 x 32 posts: a block is seen unless its 8 corners, at the
  /// block's lowest and highest heights, lie outside one side of the field;
  /// a shadow caster lies toward the sun within the distance d where the
  /// shadow ray, d tan(el) + d^2 / (2 R) above the surface, passes the highest
  /// height of all layers from the lowest, el the sun's lowest elevation over
  /// the seen blocks). Rays of the view hit what they hit in the whole scene;
  /// other rays may miss. The scene's origin is then the ground below the
  /// camera.
  std::optional<SceneViewCrop> view_crop;
};

/// Reads the keys above ("surface": bilinear|triangles), validates and Finish()es.
EmbreeSceneConfig LoadEmbreeSceneConfig(const ConfigNode& node);

/// One layer of the scene: the posts where the terrain is sampled.
struct SceneLayer {
  std::string name;
  GeoGrid grid;      ///< posts (pixel-centre registration, env/geo_raster.h)
  int layer_id = 0;  ///< reported in RayHit::layer
};

/// A local layer centred on the site: a square of 2 half_width_m, posts every spacing_m.
struct LocalLayerSpec {
  double half_width_m = 2000.0;
  double spacing_m = 2.0;
};

/// The posts of a local layer about `site` (not clipped to any coverage).
GeoGrid MakeLocalLayerGrid(const LandingFrame& site, const LocalLayerSpec& spec);

/// Layers for a terrain, sorted coarse to fine (layer_id = index):
///  - a TerrainStack (env/terrain_stack.h): one layer per stack layer (base
///    first), each at its raster's native posts when it has one, else over its
///    bounds at its resolution; the stack's blended surface is what is sampled;
///  - another source: its raster's native posts, or a grid over its bounds;
///  - a global source without a raster: a global grid every global_spacing_deg;
/// then each local layer around `site` (clipped to the terrain's bounds).
/// Layers without a raster are capped to `max_posts_per_layer` by coarsening;
/// a local layer over `max_posts_local_layer` (<= 0: max_posts_per_layer) is
/// a ConfigError.
std::vector<SceneLayer> PlanSceneLayers(const TerrainSource& terrain, const LandingFrame& site,
                                        const std::vector<LocalLayerSpec>& local_layers,
                                        double global_spacing_deg = 0.25,
                                        int64_t max_posts_per_layer = 16'000'000,
                                        int64_t max_posts_local_layer = 0);

/// Build statistics (also logged at info level).
struct EmbreeSceneStats {
  int layers = 0;
  int tiles = 0;
  int64_t posts = 0;
  int64_t hole_cells = 0;
  double sample_time_s = 0.0;  ///< sampling the terrain at the posts
  double build_time_s = 0.0;   ///< Embree geometry + BVH build
  int64_t embree_bytes = 0;    ///< peak memory reported by Embree's memory monitor
  int64_t host_bytes = 0;      ///< our own arrays (heights, tables, float vertices)
  int64_t cropped_posts = 0;   ///< posts left out by EmbreeSceneConfig::view_crop
  std::string BriefReport() const;
};

class EmbreeScene : public RayCaster {
 public:
  /// Samples `terrain` (double) at the posts of `layers` (coarse first) and
  /// builds the scene. Throws ConfigError on bad layers (empty, too many posts),
  /// DataError when a layer has no finite height at all.
  EmbreeScene(const TerrainSource& terrain, std::vector<SceneLayer> layers,
              const EmbreeSceneConfig& config = {});
  /// Builds from heights already sampled at each layer's posts (row-major,
  /// rows x cols, NaN = hole); heights[i] belongs to layers[i].
  EmbreeScene(std::vector<SceneLayer> layers, std::vector<std::vector<double>> heights,
              const EmbreeSceneConfig& config = {});
  ~EmbreeScene() override;
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RayHit CastRay(const Ray& ray) const override;
  /// Packets of 16 (rtcIntersect16), on config().num_threads threads.
  void CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits) const override;
  /// Same with an explicit thread count (benchmarks).
  void CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits, int num_threads) const;
  /// Packets of 16 (rtcIntersect16) on the calling thread. kShading: the
  /// shading normal is the bilinear interpolation, at Embree's hit in the cell,
  /// of the four corner posts' normals (central differences of the posts);
  /// NaN next to a hole. A tile's post normals (12 bytes a post) are computed
  /// when a kShading ray first hits the tile, so a frame pays for the tiles it
  /// sees only; any thread, any order gives the same normals.
  void CastRayBatch(std::span<const Ray> rays, std::span<RayHit> hits,
                    NormalDetail detail) const override;
  /// Packets of 16 (rtcOccluded16) on the calling thread: any hit within
  /// max_range_m, holes and finer-layer coverage filtered as for CastRay.
  void CalcOccludedBatch(std::span<const Ray> rays, std::span<uint8_t> occluded) const override;

  /// Threads used by CastRays(rays, hits) from now on (>= 1).
  void set_num_threads(int num_threads);

  const EmbreeSceneStats& stats() const;
  const EmbreeSceneConfig& config() const;
  const std::vector<SceneLayer>& layers() const;
  /// Origin of the scene frame G (M axes) in M.
  const Eigen::Vector3d& p_MG_M() const;
  /// The RTCScene handle (as void*) for benchmarks comparing with a bare
  /// Embree loop over the same scene; rays must be given in G (origin - p_MG_M).
  void* native_scene() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trnsim

#pragma once
// A tiled, multi-resolution triangle mesh of a TerrainSource around a landing
// site, built once on the CPU and uploaded once by the EGL renderer.
//
// Layout: the square [-half_width_m, +half_width_m]^2 of the landing frame L
// (east, north) is cut into square tiles of tile_quads * finest_spacing_m,
// clipped to the terrain: tiles outside its coverage are absent.
// Every tile holds a chain of levels of detail: level k has post spacing
// finest_spacing_m * 2^k and tile_quads / 2^k quads per edge (down to 2). Level
// posts are the level-0 posts at stride 2^k, so heights are sampled once, at
// the finest spacing (use the terrain's native post spacing, its
// resolution_m(), which is the default).
//
// Geometry: the post at L-plane (east, north) is the terrain point at that
// plane point's geodetic (lat, lon), at the terrain height h(lat, lon):
// p_MV_M = CalcCartesian(lat, lon, h), expressed in L (so the Moon's curvature
// is kept). FLOAT PRECISION: Moon-fixed coordinates are ~1.7e6 m, where a float
// resolves only 0.125 m; every vertex is therefore stored in float relative to
// its tile's origin p_LO_L (computed in double), and the renderer draws
// camera-relative: the tile origin minus the camera position is formed in
// double and only the small difference goes to the GPU.
//
// Cracks between neighbouring tiles at different levels are hidden by skirts:
// every tile edge carries a vertical curtain hanging below the edge by twice the
// largest deviation of that tile's coarser levels from its finest posts.
//
// Level selection (per frame, per tile): the coarsest level whose post spacing
// projects to at most lod_pixels pixels at the tile's nearest point, so a
// frame from 15 km uses coarse posts and one from 50 m the finest.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "env/moon.h"
#include "env/terrain.h"

namespace trnsim {

struct TerrainMeshConfig {
  /// The mesh covers [-half_width_m, half_width_m]^2 of L (east, north).
  double half_width_m = 5000.0;
  /// Level-0 post spacing [m]; 0 = the terrain's native resolution_m().
  double finest_spacing_m = 0.0;
  /// Quads per tile edge at level 0 (a power of two, 4..1024).
  int tile_quads = 64;
  /// 0: every tile carries level 0. Otherwise a tile whose centre lies d from
  /// the site starts at level floor(log2(d / detail_radius_m)) (coarser far away).
  double detail_radius_m = 0.0;
  /// GPU memory the mesh may take [MiB]; a larger mesh is a DataError.
  double gpu_memory_budget_mb = 1024.0;
  /// Throws ConfigError naming the YAML key (no file or line: see core/errors.h).
  void Validate() const;
};

/// One level of detail of one tile: (quads + 1)^2 grid vertices (row-major,
/// north-major) followed by 4 (quads + 1) skirt vertices (south, north, west,
/// east edges). Each vertex is 6 floats: position relative to the tile origin
/// in L, then the unit normal in L.
struct TerrainTileLevel {
  int level = 0;
  int quads = 0;
  double spacing_m = 0.0;
  std::vector<float> vertices;
  size_t vertex_count() const { return vertices.size() / 6; }
};

struct TerrainTile {
  /// Origin of the tile's vertex coordinates, in L (centre, at the mean height).
  Eigen::Vector3d p_LO_L = Eigen::Vector3d::Zero();
  /// Bounds of the tile's surface (and skirts) in L.
  Eigen::AlignedBox3d box_L;
  /// levels[i].level == first_level + i.
  int first_level = 0;
  std::vector<TerrainTileLevel> levels;
};

class TerrainMesh {
 public:
  /// Samples the terrain and builds the mesh, clipped to the terrain: a tile
  /// whose corners the terrain does not cover, or with a missing (NaN) height,
  /// is left out, so the mesh never extends beyond the coverage and the budget
  /// counts only the tiles kept. Throws DataError when the tiles kept would
  /// exceed config.gpu_memory_budget_mb (naming both sizes) or when no tile is
  /// left; ConfigError for an invalid config.
  static TerrainMesh Build(const TerrainSource& terrain, const LandingFrame& L,
                           const TerrainMeshConfig& config);
  /// Bytes the unclipped mesh of `config` would take on the GPU (vertices +
  /// indices), computed without sampling the terrain.
  static size_t CalcGpuBytes(const TerrainMeshConfig& config, double finest_spacing_m);

  /// Triangle indices of a level's grid plus skirts (shared by all tiles).
  static std::vector<uint32_t> MakeLevelIndices(int quads);

  /// Level for `tile` seen from p_LC_L with focal length focal_px (see top).
  int SelectLevel(const TerrainTile& tile, const Eigen::Vector3d& p_LC_L, double focal_px,
                  double lod_pixels) const;

  const LandingFrame& frame() const { return frame_; }
  const TerrainMeshConfig& config() const { return config_; }
  double finest_spacing_m() const { return finest_spacing_m_; }
  int num_levels() const { return num_levels_; }
  const std::vector<TerrainTile>& tiles() const { return tiles_; }
  /// Bounds of the whole mesh in L.
  const Eigen::AlignedBox3d& box_L() const { return box_L_; }
  size_t vertex_bytes() const;

 private:
  explicit TerrainMesh(const LandingFrame& L) : frame_(L) {}
  LandingFrame frame_;
  TerrainMeshConfig config_;
  double finest_spacing_m_ = 0.0;
  int num_levels_ = 0;
  std::vector<TerrainTile> tiles_;
  Eigen::AlignedBox3d box_L_;
};

}  // namespace trnsim

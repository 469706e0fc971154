#include "render/terrain_mesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/errors.h"

namespace trnsim {

namespace {

bool IsPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

int Log2(int n) {
  int k = 0;
  while ((1 << (k + 1)) <= n) ++k;
  return k;
}

// Number of levels of a tile with tile_quads quads at level 0 (down to 2 quads).
int LevelCount(int tile_quads) { return Log2(tile_quads); }

size_t LevelVertices(int quads) {
  const size_t n = static_cast<size_t>(quads) + 1;
  return n * n + 4 * n;
}

size_t LevelIndices(int quads) {
  const size_t q = static_cast<size_t>(quads);
  return 6 * q * q + 4 * 6 * q;
}

struct Layout {
  double s0 = 0.0;
  double tile_size = 0.0;
  int tiles_per_edge = 0;
  double start = 0.0;
  int num_levels = 0;
};

Layout MakeLayout(const TerrainMeshConfig& c, double s0) {
  Layout l;
  l.s0 = s0;
  l.tile_size = c.tile_quads * s0;
  l.tiles_per_edge = std::max(1, static_cast<int>(std::ceil(2.0 * c.half_width_m / l.tile_size)));
  l.start = -0.5 * l.tiles_per_edge * l.tile_size;
  l.num_levels = LevelCount(c.tile_quads);
  return l;
}

int FirstLevel(const TerrainMeshConfig& c, const Layout& l, double e_c, double n_c) {
  if (c.detail_radius_m <= 0.0) return 0;
  const double d = std::hypot(e_c, n_c);
  if (d <= c.detail_radius_m) return 0;
  const int k = static_cast<int>(std::floor(std::log2(d / c.detail_radius_m)));
  return std::clamp(k, 0, l.num_levels - 1);
}

// A terrain post: position and normal in L.
struct Post {
  Eigen::Vector3d p_L;
  Eigen::Vector3d n_L;
};

// NaN heights where the terrain has no value (outside its coverage or a hole).
// Heights for posts `spacing_m` apart (TerrainSource::CalcHeightAt).
Post SamplePost(const TerrainSource& terrain, const LandingFrame& L, double e, double n,
                double spacing_m) {
  const Geodetic g0 = L.GeodeticOfL(Eigen::Vector3d(e, n, 0.0));
  const double h = terrain.CalcHeightAt(g0.lat_rad, g0.lon_rad, spacing_m);
  if (!std::isfinite(h)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {Eigen::Vector3d::Constant(nan), Eigen::Vector3d::Constant(nan)};
  }
  const Eigen::Vector3d p_M = L.ellipsoid().CalcCartesian({g0.lat_rad, g0.lon_rad, h});
  const Eigen::Vector3d n_enu = terrain.CalcNormalEnu(g0.lat_rad, g0.lon_rad);
  const Eigen::Vector3d n_M = L.ellipsoid().CalcRotationEnu(g0.lat_rad, g0.lon_rad) * n_enu;
  return {L.ToL(p_M), (L.R_ML().transpose() * n_M).normalized()};
}

// Whether the terrain covers the four corners of tile (ti, tj) of the layout:
// tiles outside the coverage are left out of the mesh (clipping, see the header).
bool TileCovered(const TerrainSource& terrain, const LandingFrame& L, const Layout& lay, int ti,
                 int tj) {
  for (int c = 0; c < 4; ++c) {
    const double e = lay.start + (ti + (c & 1)) * lay.tile_size;
    const double n = lay.start + (tj + (c >> 1)) * lay.tile_size;
    const Geodetic g = L.GeodeticOfL(Eigen::Vector3d(e, n, 0.0));
    if (!terrain.Covers(g.lat_rad, g.lon_rad)) return false;
  }
  return true;
}

// GPU bytes of the tiles flagged in `covered` (row-major, tiles_per_edge^2).
size_t CalcGpuBytesOfTiles(const TerrainMeshConfig& config, const Layout& l,
                           const std::vector<char>& covered) {
  size_t bytes = 0;
  for (int k = 0; k < l.num_levels; ++k) bytes += LevelIndices(config.tile_quads >> k) * 4;
  for (int tj = 0; tj < l.tiles_per_edge; ++tj) {
    for (int ti = 0; ti < l.tiles_per_edge; ++ti) {
      if (!covered[static_cast<size_t>(tj) * l.tiles_per_edge + ti]) continue;
      const double e_c = l.start + (ti + 0.5) * l.tile_size;
      const double n_c = l.start + (tj + 0.5) * l.tile_size;
      for (int k = FirstLevel(config, l, e_c, n_c); k < l.num_levels; ++k) {
        bytes += LevelVertices(config.tile_quads >> k) * 6 * sizeof(float);
      }
    }
  }
  return bytes;
}

// Height (L z) of a level's edge, linearly interpolated at fine post j of an
// edge of fine_count posts, from the level posts at stride `stride`.
double EdgeInterp(const std::vector<double>& z_fine, int j, int stride) {
  const int j0 = (j / stride) * stride;
  if (j0 == j) return z_fine[j];
  const int j1 = j0 + stride;
  const double t = static_cast<double>(j - j0) / stride;
  return (1 - t) * z_fine[j0] + t * z_fine[j1];
}

}  // namespace

void TerrainMeshConfig::Validate() const {
  if (!(half_width_m > 0.0)) throw ConfigError("", 0, "mesh.half_width_m", "must be > 0");
  if (!(finest_spacing_m >= 0.0)) {
    throw ConfigError("", 0, "mesh.finest_spacing_m", "must be >= 0");
  }
  if (!IsPowerOfTwo(tile_quads) || tile_quads < 4 || tile_quads > 1024) {
    throw ConfigError("", 0, "mesh.tile_quads", "must be a power of two in [4, 1024]");
  }
  if (!(detail_radius_m >= 0.0)) throw ConfigError("", 0, "mesh.detail_radius_m", "must be >= 0");
  if (!(gpu_memory_budget_mb > 0.0)) {
    throw ConfigError("", 0, "gpu_memory_budget_mb", "must be > 0");
  }
}

size_t TerrainMesh::CalcGpuBytes(const TerrainMeshConfig& config, double finest_spacing_m) {
  const Layout l = MakeLayout(config, finest_spacing_m);
  return CalcGpuBytesOfTiles(
      config, l, std::vector<char>(static_cast<size_t>(l.tiles_per_edge) * l.tiles_per_edge, 1));
}

std::vector<uint32_t> TerrainMesh::MakeLevelIndices(int quads) {
  const uint32_t n = static_cast<uint32_t>(quads) + 1;
  std::vector<uint32_t> idx;
  idx.reserve(LevelIndices(quads));
  auto grid = [n](uint32_t i, uint32_t j) { return j * n + i; };
  for (uint32_t j = 0; j + 1 < n; ++j) {
    for (uint32_t i = 0; i + 1 < n; ++i) {
      const uint32_t a = grid(i, j), b = grid(i + 1, j), c = grid(i + 1, j + 1), d = grid(i, j + 1);
      idx.insert(idx.end(), {a, b, c, a, c, d});
    }
  }
  // Skirts: edge e (0 south, 1 north, 2 west, 3 east), post t along it.
  auto edge_post = [&](int e, uint32_t t) {
    switch (e) {
      case 0:
        return grid(t, 0);
      case 1:
        return grid(t, n - 1);
      case 2:
        return grid(0, t);
      default:
        return grid(n - 1, t);
    }
  };
  for (int e = 0; e < 4; ++e) {
    const uint32_t skirt0 = n * n + static_cast<uint32_t>(e) * n;
    for (uint32_t t = 0; t + 1 < n; ++t) {
      const uint32_t a = edge_post(e, t), b = edge_post(e, t + 1);
      const uint32_t as = skirt0 + t, bs = skirt0 + t + 1;
      idx.insert(idx.end(), {a, b, bs, a, bs, as});
    }
  }
  return idx;
}

TerrainMesh TerrainMesh::Build(const TerrainSource& terrain, const LandingFrame& L,
                               const TerrainMeshConfig& config) {
  config.Validate();
  const double s0 =
      config.finest_spacing_m > 0.0 ? config.finest_spacing_m : terrain.resolution_m();
  if (!(s0 > 0.0) || !std::isfinite(s0)) {
    throw DataError(terrain.description(), "terrain reports no usable resolution_m()");
  }
  const Layout lay = MakeLayout(config, s0);
  std::vector<char> covered(static_cast<size_t>(lay.tiles_per_edge) * lay.tiles_per_edge);
  for (int tj = 0; tj < lay.tiles_per_edge; ++tj) {
    for (int ti = 0; ti < lay.tiles_per_edge; ++ti) {
      covered[static_cast<size_t>(tj) * lay.tiles_per_edge + ti] =
          TileCovered(terrain, L, lay, ti, tj) ? 1 : 0;
    }
  }
  if (std::find(covered.begin(), covered.end(), 1) == covered.end()) {
    throw DataError(terrain.description(),
                    fmt::format("the terrain covers no tile of the {:.0f} m mesh around the site",
                                config.half_width_m));
  }
  const size_t bytes = CalcGpuBytesOfTiles(config, lay, covered);
  const double mib = static_cast<double>(bytes) / (1024.0 * 1024.0);
  if (mib > config.gpu_memory_budget_mb) {
    throw DataError(
        terrain.description(),
        fmt::format("terrain mesh of {:.0f} m half-width at {:.3g} m posts needs {:.0f} "
                    "MiB, more than the GPU memory budget of {:.0f} MiB; coarsen "
                    "finest_spacing_m, set detail_radius_m, shrink half_width_m or "
                    "raise gpu_memory_budget_mb",
                    config.half_width_m, s0, mib, config.gpu_memory_budget_mb));
  }

  TerrainMesh mesh(L);
  mesh.config_ = config;
  mesh.finest_spacing_m_ = s0;
  mesh.num_levels_ = lay.num_levels;
  mesh.box_L_.setEmpty();

  struct EdgeDev {
    std::vector<double> dev;  // per level (index level - first_level)
  };
  std::vector<EdgeDev> devs;
  double global_dev = 0.0;

  for (int tj = 0; tj < lay.tiles_per_edge; ++tj) {
    for (int ti = 0; ti < lay.tiles_per_edge; ++ti) {
      if (!covered[static_cast<size_t>(tj) * lay.tiles_per_edge + ti]) continue;
      const double e_min = lay.start + ti * lay.tile_size;
      const double n_min = lay.start + tj * lay.tile_size;
      const double e_c = e_min + 0.5 * lay.tile_size, n_c = n_min + 0.5 * lay.tile_size;
      TerrainTile tile;
      tile.first_level = FirstLevel(config, lay, e_c, n_c);
      const int qf = config.tile_quads >> tile.first_level;
      const double sf = s0 * (1 << tile.first_level);
      const int nf = qf + 1;
      std::vector<Post> posts(static_cast<size_t>(nf) * nf);
      double z_sum = 0.0;
      for (int j = 0; j < nf; ++j) {
        for (int i = 0; i < nf; ++i) {
          Post& p = posts[static_cast<size_t>(j) * nf + i];
          p = SamplePost(terrain, L, e_min + i * sf, n_min + j * sf, sf);
          z_sum += p.p_L.z();
        }
      }
      bool complete = std::isfinite(z_sum);

      // True edge heights at level-0 spacing (for the skirt depths).
      const int n0 = config.tile_quads + 1;
      std::vector<std::vector<double>> z_edge(4, std::vector<double>(n0));
      for (int t = 0; t < n0; ++t) {
        const double u = t * s0;
        z_edge[0][t] = SamplePost(terrain, L, e_min + u, n_min, s0).p_L.z();
        z_edge[1][t] = SamplePost(terrain, L, e_min + u, n_min + lay.tile_size, s0).p_L.z();
        z_edge[2][t] = SamplePost(terrain, L, e_min, n_min + u, s0).p_L.z();
        z_edge[3][t] = SamplePost(terrain, L, e_min + lay.tile_size, n_min + u, s0).p_L.z();
        for (int e = 0; e < 4; ++e) complete = complete && std::isfinite(z_edge[e][t]);
      }
      if (!complete) continue;  // a hole or the coverage's edge: the tile is absent
      tile.p_LO_L = Eigen::Vector3d(e_c, n_c, z_sum / posts.size());
      EdgeDev ed;
      for (int k = tile.first_level; k < lay.num_levels; ++k) {
        const int stride0 = 1 << k;  // level-k stride in level-0 posts
        double dev = 0.0;
        for (int e = 0; e < 4; ++e) {
          for (int t = 0; t < n0; ++t) {
            dev = std::max(dev, std::abs(EdgeInterp(z_edge[e], t, stride0) - z_edge[e][t]));
          }
        }
        ed.dev.push_back(dev);
        global_dev = std::max(global_dev, dev);
      }
      devs.push_back(std::move(ed));

      for (int k = tile.first_level; k < lay.num_levels; ++k) {
        TerrainTileLevel lev;
        lev.level = k;
        lev.quads = config.tile_quads >> k;
        lev.spacing_m = s0 * (1 << k);
        lev.vertices.reserve(LevelVertices(lev.quads) * 6);
        const int stride = 1 << (k - tile.first_level);
        auto push = [&](const Eigen::Vector3d& p_L, const Eigen::Vector3d& n_L) {
          const Eigen::Vector3d d = p_L - tile.p_LO_L;  // double, then float
          lev.vertices.insert(lev.vertices.end(),
                              {static_cast<float>(d.x()), static_cast<float>(d.y()),
                               static_cast<float>(d.z()), static_cast<float>(n_L.x()),
                               static_cast<float>(n_L.y()), static_cast<float>(n_L.z())});
        };
        auto post = [&](int i, int j) -> const Post& {
          return posts[static_cast<size_t>(j * stride) * nf + i * stride];
        };
        for (int j = 0; j <= lev.quads; ++j) {
          for (int i = 0; i <= lev.quads; ++i) push(post(i, j).p_L, post(i, j).n_L);
        }
        tile.levels.push_back(std::move(lev));
      }
      mesh.tiles_.push_back(std::move(tile));
    }
  }

  if (mesh.tiles_.empty()) {
    throw DataError(terrain.description(),
                    "the terrain has no complete tile of the mesh around the site");
  }

  // Skirts, now that the global deviation is known (see the header).
  const double margin = 0.05 * s0;
  for (size_t ti = 0; ti < mesh.tiles_.size(); ++ti) {
    TerrainTile& tile = mesh.tiles_[ti];
    tile.box_L.setEmpty();
    for (size_t li = 0; li < tile.levels.size(); ++li) {
      TerrainTileLevel& lev = tile.levels[li];
      const double depth = devs[ti].dev[li] + global_dev + margin;
      const int n = lev.quads + 1;
      auto vtx = [&](int i, int j) { return static_cast<size_t>(j * n + i) * 6; };
      const std::vector<float> grid = lev.vertices;
      for (int e = 0; e < 4; ++e) {
        for (int t = 0; t < n; ++t) {
          const size_t v = e == 0   ? vtx(t, 0)
                           : e == 1 ? vtx(t, n - 1)
                           : e == 2 ? vtx(0, t)
                                    : vtx(n - 1, t);
          lev.vertices.insert(lev.vertices.end(),
                              {grid[v], grid[v + 1], static_cast<float>(grid[v + 2] - depth),
                               grid[v + 3], grid[v + 4], grid[v + 5]});
        }
      }
      for (size_t v = 0; v < lev.vertices.size(); v += 6) {
        tile.box_L.extend(tile.p_LO_L + Eigen::Vector3d(lev.vertices[v], lev.vertices[v + 1],
                                                        lev.vertices[v + 2]));
      }
    }
    mesh.box_L_.extend(tile.box_L);
  }
  return mesh;
}

int TerrainMesh::SelectLevel(const TerrainTile& tile, const Eigen::Vector3d& p_LC_L,
                             double focal_px, double lod_pixels) const {
  const double d = std::max(tile.box_L.exteriorDistance(p_LC_L), 1e-3);
  // Coarsest k with spacing_k * f / d <= lod_pixels.
  const double ratio = lod_pixels * d / (focal_px * finest_spacing_m_);
  int k = ratio >= 1.0 ? static_cast<int>(std::floor(std::log2(ratio))) : 0;
  k = std::clamp(k, tile.first_level, num_levels_ - 1);
  return k;
}

size_t TerrainMesh::vertex_bytes() const {
  size_t b = 0;
  for (const TerrainTile& t : tiles_) {
    for (const TerrainTileLevel& l : t.levels) b += l.vertices.size() * sizeof(float);
  }
  return b;
}

}  // namespace trnsim

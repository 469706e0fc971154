#pragma once
// A terrain stack: a coarse base (a global DEM, or the bare ellipsoid h = 0)
// under finer local layers (regional DEMs, procedural regions), blended
// without a step at the seams, so that a descent sees one consistent surface
// from orbit to touchdown. The stack is itself a TerrainSource.
//
// Blending. Layers are applied in the order added (coarse to fine):
//   h = base(lat, lon)
//   for each layer i:  w = w_i(lat, lon)
//     replace: h = (1 - w) h + w h_i     (h_i: absolute heights, e.g. a local DEM)
//     add:     h = h + w h_i             (h_i: detail on top, e.g. procedural craters)
// The weight is 0 outside the layer and on its edge and rises to 1 at
// `blend_margin_m` inside the edge:
//   t = clamp(d / margin, 0, 1),  w = t^3 (10 - 15 t + 6 t^2)   (smootherstep, C2)
// with d the distance [m] from (lat, lon) to the nearest edge of the layer's
// lat/lon box (a global layer has w = 1). Heights are therefore continuous
// across every seam, and so are their first and second derivatives apart from
// the change in the layer heights themselves. The default margin is 10 % of the
// layer's smaller side. A layer point that is NaN (a hole) is skipped.
//
// Configuration (YAML, paths relative to the file, see LoadTerrainStackConfig):
//   terrain:
//     site: {lat_deg: 0.0, lon_deg: 0.0}       # optional: checked against every DEM
//     base: ellipsoid                           # or a DEM path, or {dem: path, ...}
//     layers:
//       - procedural: {size_m: [20000, 20000], resolution_m: 5, ...}
//         mode: add                             # default add for procedural
//         blend_margin_m: 2000
//       - procedural_file: procedural_site.yaml
//         interpolation: bicubic                # default bilinear (faceted shading)
//       - dem: local_dem.tif                    # default mode replace
//         interpolation: bicubic
//       - detail: {size_m: [40000, 400000], center_m: [0, -180000], finest_m: 0.1}
// Procedural layers without their own site_lat_deg/site_lon_deg use `site`.
// A `detail` layer (env/world_detail.h, default mode add) is evaluated where
// and at the post spacing it is asked for; its blend weight uses the distance
// to the edge of its plane rectangle, so it works at the poles.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "env/dem.h"
#include "env/procedural.h"
#include "env/terrain.h"
#include "env/world_detail.h"

namespace trnsim {

class ConfigNode;

enum class BlendMode { kReplace, kAdd };
std::string BlendModeToString(BlendMode m);
BlendMode StringToBlendMode(std::string_view name);

struct TerrainLayerOptions {
  BlendMode mode = BlendMode::kReplace;
  double blend_margin_m = 0.0;  // 0: 10 % of the layer's smaller side
};

/// What other modules need to mesh or sample a layer.
struct TerrainLayerInfo {
  std::string description;
  GeoBox bounds;
  double resolution_m = 0.0;
  double blend_margin_m = 0.0;  // resolved
  BlendMode mode = BlendMode::kReplace;
  const TerrainSource* source = nullptr;  // owned by the stack
  const GeoRaster* raster = nullptr;      // ellipsoidal raster when there is one
};

class TerrainStack final : public TerrainSource {
 public:
  /// `base`: the coarse source; nullptr gives the bare ellipsoid.
  explicit TerrainStack(std::unique_ptr<TerrainSource> base = nullptr);

  /// Adds a finer layer on top of those already added.
  void AddLayer(std::unique_ptr<TerrainSource> layer, TerrainLayerOptions options = {});

  double CalcHeight(double lat_rad, double lon_rad) const override;
  /// Differences over the finest resolution present at (lat, lon).
  Eigen::Vector3d CalcNormalEnu(double lat_rad, double lon_rad) const override;
  bool Covers(double lat_rad, double lon_rad) const override;
  GeoBox bounds() const override { return base_->bounds(); }
  /// The finest resolution of all layers.
  double resolution_m() const override;
  std::string description() const override;

  /// Heights for posts `spacing_m` apart: each layer's CalcHeightAt.
  double CalcHeightAt(double lat_rad, double lon_rad, double spacing_m) const override;
  /// Each source's PrefetchGrid.
  void PrefetchGrid(const GeoGrid& grid, double spacing_m, int threads) const override;
  bool has_levels_of_detail() const override;
  /// The finest resolution of the layers with weight > 0 at (lat, lon).
  double CalcResolutionAt(double lat_rad, double lon_rad) const;
  /// Blend weight of layer i at (lat, lon) (0 outside, 1 in its interior).
  double CalcLayerWeight(int i, double lat_rad, double lon_rad) const;

  const TerrainSource& base() const { return *base_; }
  int num_layers() const { return static_cast<int>(layers_.size()); }
  const TerrainSource& layer(int i) const { return *layers_.at(i).source; }
  /// Base first (index 0), then the layers in order.
  std::vector<TerrainLayerInfo> CalcLayerInfo() const;

 private:
  struct Layer {
    std::unique_ptr<TerrainSource> source;
    TerrainLayerOptions options;  // margin resolved
    GeoBox box;
  };
  std::unique_ptr<TerrainSource> base_;
  std::vector<Layer> layers_;
};

// ---- configuration ----

struct TerrainLayerConfig {
  enum class Kind { kProcedural, kDem, kDetail };
  Kind kind = Kind::kProcedural;
  ProceduralTerrainConfig procedural;
  Interpolation procedural_interpolation = Interpolation::kBilinear;
  WorldDetailConfig detail;
  DemConfig dem;
  TerrainLayerOptions options;
  // Where the layer was defined (for errors found when building the stack).
  std::string file;
  int line = 0;
  std::string key;
};

struct TerrainStackConfig {
  bool has_site = false;
  double site_lat_rad = 0.0;
  double site_lon_rad = 0.0;
  std::optional<DemConfig> base;  // empty: the ellipsoid
  std::string base_file;
  int base_line = 0;
  std::string base_key;
  std::vector<TerrainLayerConfig> layers;
};

/// Reads a `terrain:` mapping (the node itself, not its parent). Detail layers
/// without their own site take `terrain.site`, else the default site when
/// one is given (a scenario's), else fail naming the key.
TerrainStackConfig LoadTerrainStackConfig(const ConfigNode& node, bool has_default_site = false,
                                          double default_lat_rad = 0.0,
                                          double default_lon_rad = 0.0);
/// Reads the `terrain:` mapping of a YAML file.
TerrainStackConfig LoadTerrainStackConfigFile(const std::filesystem::path& path);

/// Builds the stack (loads DEMs, generates procedural layers). When the config
/// has a site, a DEM (base or layer) that does not cover it is a ConfigError
/// naming the file, line and key.
std::unique_ptr<TerrainStack> MakeTerrainStack(const TerrainStackConfig& config,
                                               const ProgressFn& progress = {});

}  // namespace trnsim

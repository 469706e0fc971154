#include "env/terrain_stack.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/config.h"
#include "core/errors.h"
#include "core/log.h"

namespace trnsim {

std::string BlendModeToString(BlendMode m) { return m == BlendMode::kAdd ? "add" : "replace"; }

BlendMode StringToBlendMode(std::string_view name) {
  if (name == "add") return BlendMode::kAdd;
  if (name == "replace") return BlendMode::kReplace;
  throw std::invalid_argument("unknown blend mode '" + std::string(name) +
                              "' (expected add or replace)");
}

namespace {
// Eastward angle from lon_min to lon in [0, 2 pi).
double EastOf(double lon, double lon_min) {
  double d = WrapLongitude(lon - lon_min);
  if (d < 0) d += 2 * kPi;
  return d;
}
double LonSpan(const GeoBox& b) {
  double s = WrapLongitude(b.lon_max_rad - b.lon_min_rad);
  if (s < 0) s += 2 * kPi;
  return s;
}
bool WrapsLon(const GeoBox& b) {
  return b.global || (b.lon_min_rad <= -kPi + 1e-12 && b.lon_max_rad >= kPi - 1e-12);
}
}  // namespace

TerrainStack::TerrainStack(std::unique_ptr<TerrainSource> base) : base_(std::move(base)) {
  if (!base_) base_ = std::make_unique<EllipsoidTerrain>();
}

void TerrainStack::AddLayer(std::unique_ptr<TerrainSource> layer, TerrainLayerOptions options) {
  if (!layer) throw std::invalid_argument("TerrainStack::AddLayer: null layer");
  Layer l;
  l.box = layer->bounds();
  if (!(options.blend_margin_m > 0)) {
    const double a = Ellipsoid::Moon().a();
    const double lat_c = 0.5 * (l.box.lat_min_rad + l.box.lat_max_rad);
    const double h = (l.box.lat_max_rad - l.box.lat_min_rad) * a;
    const double w = WrapsLon(l.box) ? 1e300 : LonSpan(l.box) * a * std::cos(lat_c);
    options.blend_margin_m = 0.1 * std::min(h, w);
  }
  l.options = options;
  l.source = std::move(layer);
  spdlog::info("terrain stack: layer {} '{}', {} with a {:.4g} m blend margin", layers_.size() + 1,
               l.source->description(), BlendModeToString(l.options.mode),
               l.options.blend_margin_m);
  layers_.push_back(std::move(l));
}

double TerrainStack::CalcLayerWeight(int i, double lat, double lon) const {
  const Layer& l = layers_.at(i);
  const double d_own = l.source->CalcEdgeDistance_m(lat, lon);
  if (!std::isnan(d_own)) {
    if (!(d_own > 0)) return 0.0;
    const double t = std::min(1.0, d_own / l.options.blend_margin_m);
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
  }
  if (!l.source->Covers(lat, lon)) return 0.0;
  const GeoBox& b = l.box;
  if (b.global) return 1.0;
  const Ellipsoid& e = Ellipsoid::Moon();
  const double a = e.a();
  double d = 1e300;
  if (b.lat_min_rad > -kPi / 2) d = std::min(d, (lat - b.lat_min_rad) * a);
  if (b.lat_max_rad < kPi / 2) d = std::min(d, (b.lat_max_rad - lat) * a);
  if (!WrapsLon(b)) {
    const double east = EastOf(lon, b.lon_min_rad);
    const double span = LonSpan(b);
    const double r = a * std::cos(lat);
    d = std::min(d, std::min(east, std::max(0.0, span - east)) * r);
  }
  if (!(d > 0)) return 0.0;
  const double t = std::min(1.0, d / l.options.blend_margin_m);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

double TerrainStack::CalcHeight(double lat, double lon) const {
  return CalcHeightAt(lat, lon, 0.0);
}

bool TerrainStack::has_levels_of_detail() const {
  if (base_->has_levels_of_detail()) return true;
  for (const Layer& l : layers_) {
    if (l.source->has_levels_of_detail()) return true;
  }
  return false;
}

double TerrainStack::CalcHeightAt(double lat, double lon, double spacing_m) const {
  double h = base_->CalcHeightAt(lat, lon, spacing_m);
  for (int i = 0; i < num_layers(); ++i) {
    const double w = CalcLayerWeight(i, lat, lon);
    if (w <= 0.0) continue;
    const double hl = layers_[i].source->CalcHeightAt(lat, lon, spacing_m);
    if (!std::isfinite(hl)) continue;
    if (layers_[i].options.mode == BlendMode::kAdd) {
      h += w * hl;
    } else {
      h = std::isfinite(h) ? h + w * (hl - h) : (w >= 1.0 ? hl : h);
    }
  }
  return h;
}

void TerrainStack::PrefetchGrid(const GeoGrid& grid, double spacing_m, int threads) const {
  base_->PrefetchGrid(grid, spacing_m, threads);
  for (const Layer& l : layers_) l.source->PrefetchGrid(grid, spacing_m, threads);
}

double TerrainStack::CalcResolutionAt(double lat, double lon) const {
  double res = base_->resolution_m();
  for (int i = 0; i < num_layers(); ++i) {
    if (CalcLayerWeight(i, lat, lon) > 0.0) res = std::min(res, layers_[i].source->resolution_m());
  }
  return res;
}

Eigen::Vector3d TerrainStack::CalcNormalEnu(double lat, double lon) const {
  const Ellipsoid& e = Ellipsoid::Moon();
  const double r = e.CalcSurfaceRadius(lat);
  const double ds = CalcResolutionAt(lat, lon);
  const double dlat = ds / r;
  const double dlon = ds / (r * std::max(std::cos(lat), 1e-9));
  const double hx1 = CalcHeight(lat, lon + dlon), hx0 = CalcHeight(lat, lon - dlon);
  const double lat_hi = std::min(lat + dlat, kPi / 2), lat_lo = std::max(lat - dlat, -kPi / 2);
  const double hy1 = CalcHeight(lat_hi, lon), hy0 = CalcHeight(lat_lo, lon);
  const double dhdx = (hx1 - hx0) / (2 * ds);
  const double dy = (lat_hi - lat_lo) * r;
  const double dhdy = dy > 0 ? (hy1 - hy0) / dy : 0.0;
  if (!std::isfinite(dhdx) || !std::isfinite(dhdy)) return TerrainSource::CalcNormalEnu(lat, lon);
  return Eigen::Vector3d(-dhdx, -dhdy, 1.0).normalized();
}

bool TerrainStack::Covers(double lat, double lon) const { return base_->Covers(lat, lon); }

double TerrainStack::resolution_m() const {
  double res = base_->resolution_m();
  for (const auto& l : layers_) res = std::min(res, l.source->resolution_m());
  return res;
}

std::string TerrainStack::description() const {
  std::string s = "stack: base " + base_->description();
  for (const auto& l : layers_) s += " + " + l.source->description();
  return s;
}

std::vector<TerrainLayerInfo> TerrainStack::CalcLayerInfo() const {
  std::vector<TerrainLayerInfo> out;
  TerrainLayerInfo b;
  b.description = base_->description();
  b.bounds = base_->bounds();
  b.resolution_m = base_->resolution_m();
  b.source = base_.get();
  b.raster = base_->ellipsoidal_raster();
  out.push_back(b);
  for (const auto& l : layers_) {
    TerrainLayerInfo i;
    i.description = l.source->description();
    i.bounds = l.box;
    i.resolution_m = l.source->resolution_m();
    i.blend_margin_m = l.options.blend_margin_m;
    i.mode = l.options.mode;
    i.source = l.source.get();
    i.raster = l.source->ellipsoidal_raster();
    out.push_back(i);
  }
  return out;
}

// ---------------------------------------------------------------- config

namespace {
void ReadLayerOptions(const ConfigNode& n, TerrainLayerOptions* o) {
  std::string mode = BlendModeToString(o->mode);
  n.Read("mode", &mode);
  try {
    o->mode = StringToBlendMode(mode);
  } catch (const std::invalid_argument& e) {
    n.Fail("mode", e.what());
  }
  n.Read("blend_margin_m", &o->blend_margin_m);
  n.CheckRange("blend_margin_m", o->blend_margin_m, 0.0, 1e7);
}
}  // namespace

TerrainStackConfig LoadTerrainStackConfig(const ConfigNode& node, bool has_default_site,
                                          double default_lat, double default_lon) {
  TerrainStackConfig cfg;
  if (node.Has("site")) {
    const ConfigNode s = node.Child("site");
    s.ReadDegreesRequired("lat_deg", &cfg.site_lat_rad);
    s.CheckRange("lat_deg", cfg.site_lat_rad * kRadToDeg, -90.0, 90.0);
    s.ReadDegreesRequired("lon_deg", &cfg.site_lon_rad);
    s.CheckRange("lon_deg", cfg.site_lon_rad * kRadToDeg, -360.0, 360.0);
    s.Finish();
    cfg.has_site = true;
  }
  if (node.Has("base")) {
    std::string base;
    bool is_map = false;
    try {
      node.Read("base", &base);
    } catch (const ConfigError&) {
      is_map = true;
    }
    cfg.base_file = node.file();
    cfg.base_key = node.path().empty() ? "base" : node.path() + ".base";
    cfg.base_line = node.line();
    if (is_map) {
      const ConfigNode b = node.Child("base");
      DemConfig d;
      b.Require("dem");
      b.ReadPath("dem", &d.path);
      ReadDemOptions(b, &d);
      b.Finish();
      cfg.base_line = b.line();
      cfg.base = d;
    } else if (base != "ellipsoid") {
      DemConfig d;
      node.ReadPath("base", &d.path);
      cfg.base = d;
    }
  }
  int index = 0;
  for (const ConfigNode& l : node.Sequence("layers")) {
    TerrainLayerConfig lc;
    lc.file = l.file();
    lc.line = l.line();
    lc.key = l.path();
    const int kinds = (l.Has("procedural") ? 1 : 0) + (l.Has("procedural_file") ? 1 : 0) +
                      (l.Has("dem") ? 1 : 0) + (l.Has("detail") ? 1 : 0);
    if (kinds != 1) {
      throw ConfigError(l.file(), l.line(), l.path(),
                        "a layer needs exactly one of procedural, procedural_file, dem or detail");
    }
    if (l.Has("detail")) {
      lc.kind = TerrainLayerConfig::Kind::kDetail;
      lc.options.mode = BlendMode::kAdd;
      const ConfigNode d = l.Child("detail");
      if (!cfg.has_site && !has_default_site && !d.Has("site_lat_deg")) {
        d.Fail("site_lat_deg", "a detail layer needs a site: terrain.site or its own site_lat_deg");
      }
      lc.detail = LoadWorldDetailConfig(d, cfg.has_site ? cfg.site_lat_rad : default_lat,
                                        cfg.has_site ? cfg.site_lon_rad : default_lon);
      lc.options.blend_margin_m =
          lc.detail.blend_margin_m > 0
              ? lc.detail.blend_margin_m
              : 0.05 * std::min(lc.detail.size_east_m, lc.detail.size_north_m);
    } else if (l.Has("dem")) {
      lc.kind = TerrainLayerConfig::Kind::kDem;
      lc.options.mode = BlendMode::kReplace;
      l.ReadPath("dem", &lc.dem.path);
      ReadDemOptions(l, &lc.dem);
    } else {
      lc.kind = TerrainLayerConfig::Kind::kProcedural;
      lc.options.mode = BlendMode::kAdd;
      ConfigNode p = ConfigNode::LoadString("{}", l.file());
      if (l.Has("procedural")) {
        p = l.Child("procedural");
      } else {
        std::filesystem::path file;
        l.ReadPath("procedural_file", &file);
        p = ConfigNode::LoadFile(file);
      }
      const bool own_site = p.Has("site_lat_deg") || p.Has("site_lon_deg");
      lc.procedural = LoadProceduralTerrainConfig(p);
      std::string interp = InterpolationToString(lc.procedural_interpolation);
      l.Read("interpolation", &interp);
      try {
        lc.procedural_interpolation = StringToInterpolation(interp);
      } catch (const std::invalid_argument& e) {
        l.Fail("interpolation", e.what());
      }
      if (!own_site && cfg.has_site) {
        lc.procedural.site_lat_rad = cfg.site_lat_rad;
        lc.procedural.site_lon_rad = cfg.site_lon_rad;
      }
    }
    ReadLayerOptions(l, &lc.options);
    l.Finish();
    cfg.layers.push_back(lc);
    ++index;
  }
  node.Finish();
  return cfg;
}

TerrainStackConfig LoadTerrainStackConfigFile(const std::filesystem::path& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.Require("terrain");
  const ConfigNode t = root.Child("terrain");
  TerrainStackConfig cfg = LoadTerrainStackConfig(t);
  root.Finish();
  return cfg;
}

namespace {
std::string FormatBox(const GeoBox& b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "lat [%.6f, %.6f] deg, lon [%.6f, %.6f] deg",
                b.lat_min_rad * kRadToDeg, b.lat_max_rad * kRadToDeg, b.lon_min_rad * kRadToDeg,
                b.lon_max_rad * kRadToDeg);
  return buf;
}

void CheckSite(const TerrainStackConfig& cfg, const TerrainSource& dem,
               const std::filesystem::path& path, const std::string& file, int line,
               const std::string& key) {
  if (!cfg.has_site) return;
  if (!dem.Covers(cfg.site_lat_rad, cfg.site_lon_rad)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "site (%.6f, %.6f) deg", cfg.site_lat_rad * kRadToDeg,
                  cfg.site_lon_rad * kRadToDeg);
    throw ConfigError(file, line, key,
                      std::string(buf) + " lies outside DEM " + path.string() + " (" +
                          FormatBox(dem.bounds()) + ")");
  }
}
}  // namespace

std::unique_ptr<TerrainStack> MakeTerrainStack(const TerrainStackConfig& cfg,
                                               const ProgressFn& progress) {
  std::unique_ptr<TerrainSource> base;
  if (cfg.base) {
    auto dem = LoadDem(*cfg.base);
    CheckSite(cfg, *dem, cfg.base->path, cfg.base_file, cfg.base_line, cfg.base_key);
    base = std::move(dem);
  }
  auto stack = std::make_unique<TerrainStack>(std::move(base));
  for (const TerrainLayerConfig& lc : cfg.layers) {
    if (lc.kind == TerrainLayerConfig::Kind::kDem) {
      auto dem = LoadDem(lc.dem);
      CheckSite(cfg, *dem, lc.dem.path, lc.file, lc.line, lc.key + ".dem");
      stack->AddLayer(std::move(dem), lc.options);
    } else if (lc.kind == TerrainLayerConfig::Kind::kDetail) {
      stack->AddLayer(std::make_unique<WorldDetailTerrain>(lc.detail), lc.options);
    } else {
      stack->AddLayer(
          MakeProceduralTerrainSource(lc.procedural, lc.procedural_interpolation, progress),
          lc.options);
    }
  }
  return stack;
}

}  // namespace trnsim

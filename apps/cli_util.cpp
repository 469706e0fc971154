#include "apps/cli_util.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "apps/commands.h"
#include "core/errors.h"
#include "core/log.h"
#include "render/scene_renderer.h"

namespace trnsim::apps {

std::vector<double> ParseNumbers(const std::string& text, const char* what, size_t count) {
  std::string s = text;
  for (char& c : s) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(s);
  std::vector<double> v;
  double x = 0;
  while (in >> x) v.push_back(x);
  if (!in.eof() || (count > 0 && v.size() != count) || v.empty()) {
    throw UsageError(fmt::format("{} '{}': expected {} numbers", what, text,
                                 count > 0 ? std::to_string(count) : "some"));
  }
  for (double y : v) {
    if (!std::isfinite(y)) {
      throw UsageError(fmt::format("{} '{}': numbers must be finite", what, text));
    }
  }
  return v;
}

LandingFrame ResolveSite(const TerrainSource& dem, const std::string& dem_path,
                         const std::string& site) {
  double lat = 0, lon = 0;
  if (!site.empty()) {
    const std::vector<double> ll = ParseNumbers(site, "--site", 2);
    if (std::abs(ll[0]) > 90) {
      throw UsageError(fmt::format("--site '{}': latitude beyond +-90 deg", site));
    }
    lat = ll[0] * kDegToRad;
    lon = WrapLongitude(ll[1] * kDegToRad);
  } else {
    const GeoBox b = dem.bounds();
    lat = 0.5 * (b.lat_min_rad + b.lat_max_rad);
    double lon_max = b.lon_max_rad;
    if (lon_max < b.lon_min_rad) lon_max += 2 * kPi;
    lon = WrapLongitude(0.5 * (b.lon_min_rad + lon_max));
  }
  if (!dem.Covers(lat, lon)) {
    throw DataError(dem_path, fmt::format("the site ({:.6f}, {:.6f}) deg is outside the DEM",
                                          lat * kRadToDeg, lon * kRadToDeg));
  }
  return LandingFrame(lat, lon);
}

std::unique_ptr<TerrainStack> OpenWorld(const std::string& path, std::string* site) {
  TerrainStackConfig tc;
  std::unique_ptr<TerrainStack> world;
  try {
    tc = LoadTerrainStackConfigFile(path);
    world = MakeTerrainStack(tc);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(path, 0, "terrain", e.what());
  }
  if (site && site->empty() && tc.has_site) {
    *site =
        fmt::format("{:.12f},{:.12f}", tc.site_lat_rad * kRadToDeg, tc.site_lon_rad * kRadToDeg);
  }
  return world;
}

std::vector<SceneLayer> PlanFrameScene(const TerrainSource& terrain, const LandingFrame& L,
                                       const Eigen::Vector3d& p_LS_L, double height_m,
                                       double half_fov_rad, int pixels_across) {
  const double footprint = height_m * std::tan(half_fov_rad);
  const double gsd = 2.0 * footprint / pixels_across;
  const LocalLayerSpec local{std::hypot(p_LS_L.x(), p_LS_L.y()) + 1.2 * footprint, 0.5 * gsd};
  spdlog::info("scene: a local layer of +-{:.0f} m at {:.3g} m posts under the frame",
               local.half_width_m, local.spacing_m);
  return PlanSceneLayers(terrain, L, {local}, 0.25, 1'000'000, 16'000'000);
}

Pose ParseViewPose(const std::string& pose) {
  const std::vector<double> p = ParseNumbers(pose, "--pose", 6);
  return MakeViewPoseInL({p[0], p[1], p[2]}, p[3] * kDegToRad, p[4] * kDegToRad, p[5] * kDegToRad);
}

std::string ResolveShippedData(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.rfind("data/", 0) != 0 || fs::exists(path, ec)) return path;
  const fs::path src = fs::path(TRNSIM_DATA_DIR) / path.substr(5);
  return fs::exists(src, ec) ? src.string() : path;
}

}  // namespace trnsim::apps

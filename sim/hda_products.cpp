// Files of a hazard map (sim/hda_products.h).

#include "sim/hda_products.h"

#include <nlohmann/json.hpp>

#include <cmath>

#include "core/output.h"
#include "env/dem.h"
#include "render/image_io.h"

namespace trnsim {
namespace {

// The East/North grid resampled onto a lat/lon grid of the same spacing
// centred on the grid's centre.
GeoRaster ToGeoRaster(const ElevationGrid& g, const std::vector<float>& values,
                      const LandingFrame& L) {
  const double ec = 0.5 * (g.e_of(0) + g.e_of(g.cols - 1));
  const double nc = 0.5 * (g.n_of(0) + g.n_of(g.rows - 1));
  const Geodetic c = L.GeodeticOfL(Eigen::Vector3d(ec, nc, 0.0));
  const GeoGrid geo =
      MakeLocalGrid(c.lat_rad, c.lon_rad, std::max(2, g.cols) * g.resolution_m,
                    std::max(2, g.rows) * g.resolution_m, g.resolution_m, L.ellipsoid());
  GeoRaster out(geo, std::numeric_limits<float>::quiet_NaN());
  for (int r = 0; r < geo.rows; ++r) {
    for (int k = 0; k < geo.cols; ++k) {
      const Eigen::Vector3d p_L =
          L.ToL(L.ellipsoid().CalcCartesian({geo.lat_of_row(r), geo.lon_of_col(k), 0.0}));
      int i = 0, j = 0;
      if (g.CellOf(p_L.x(), p_L.y(), &i, &j)) out.at(r, k) = values[g.index(i, j)];
    }
  }
  out.Update();
  return out;
}

void WriteHazardPng(const std::filesystem::path& path, const HdaResult& r,
                    double footprint_diameter_m) {
  const ElevationGrid& g = r.elevation;
  Image<uint16_t> img;
  img.width = g.cols;
  img.height = g.rows;
  img.pixels.assign(static_cast<size_t>(g.cols) * g.rows, 0);
  auto set = [&](int i, int j, uint16_t v) {
    if (i >= 0 && j >= 0 && i < g.rows && j < g.cols)
      img.pixels[static_cast<size_t>(g.rows - 1 - i) * g.cols + j] = v;
  };
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      const float h = r.hazard[g.index(i, j)];
      set(i, j, std::isnan(h) ? 0 : (h > 0.5f ? 70 : 180));
    }
  }
  const double res = g.resolution_m;
  int ti = 0, tj = 0;
  if (g.CellOf(r.target_en_m.x(), r.target_en_m.y(), &ti, &tj)) {
    const int arm = std::max(3, static_cast<int>(1.0 / res));
    for (int d = -arm; d <= arm; ++d) {
      set(ti + d, tj, 255);
      set(ti, tj + d, 255);
    }
  }
  if (r.ok()) {
    int si = 0, sj = 0;
    g.CellOf(r.site_en_m.x(), r.site_en_m.y(), &si, &sj);
    const double radius_cells = 0.5 * footprint_diameter_m / res;
    const int steps = std::max(64, static_cast<int>(8.0 * radius_cells));
    for (int k = 0; k < steps; ++k) {
      const double a = 2.0 * kPi * k / steps;
      set(si + static_cast<int>(std::lround(radius_cells * std::sin(a))),
          sj + static_cast<int>(std::lround(radius_cells * std::cos(a))), 255);
    }
    set(si, sj, 255);
  }
  WriteGrayImage(path, img, 8);
}

}  // namespace

Geodetic CalcHdaSiteGeodetic(const HdaResult& r, const LandingFrame& L) {
  const double z = std::isfinite(r.site.height_m) ? r.site.height_m : 0.0;
  return L.GeodeticOfL(Eigen::Vector3d(r.site_en_m.x(), r.site_en_m.y(), z));
}

std::string MakeHdaResultJson(const HdaResult& r, const LandingFrame& L, const HdaConfig& config,
                              const HdaTruthScore* truth) {
  nlohmann::json j;
  j["status"] = HdaStatusToString(r.status);
  j["reason"] = r.reason;
  if (r.ok()) {
    const Geodetic g = CalcHdaSiteGeodetic(r, L);
    j["site"] = {{"lat_deg", g.lat_rad * kRadToDeg},
                 {"lon_deg", g.lon_rad * kRadToDeg},
                 {"e_m", r.site_en_m.x()},
                 {"n_m", r.site_en_m.y()},
                 {"height_m", r.site.height_m},
                 {"slope_deg", r.site.slope_rad * kRadToDeg},
                 {"roughness_m", r.site.roughness_m},
                 {"distance_to_target_m", (r.site_en_m - r.target_en_m).norm()}};
  }
  j["grid_resolution_m"] = r.elevation.resolution_m;
  j["hazard_fraction"] = r.hazard_fraction;
  j["data_fraction"] = r.data_fraction;
  j["grid"] = {{"rows", r.elevation.rows},
               {"cols", r.elevation.cols},
               {"e0_m", r.elevation.e0_m},
               {"n0_m", r.elevation.n0_m}};
  j["landing_frame"] = {{"lat_deg", L.lat_rad() * kRadToDeg}, {"lon_deg", L.lon_rad() * kRadToDeg}};
  j["target_en_m"] = {r.target_en_m.x(), r.target_en_m.y()};
  j["frames_used"] = r.frames_used;
  j["points_in"] = r.points_in;
  j["points_filtered"] = r.points_filtered;
  j["sites_checked"] = r.sites_checked;
  j["vehicle"] = {{"footprint_diameter_m", config.vehicle.footprint_diameter_m},
                  {"max_slope_deg", config.vehicle.max_slope_rad * kRadToDeg},
                  {"max_roughness_m", config.vehicle.max_roughness_m}};
  if (truth) {
    nlohmann::json t = {{"false_negative_rate", truth->false_negative_rate},
                        {"false_positive_rate", truth->false_positive_rate},
                        {"true_positive", truth->true_positive},
                        {"false_negative", truth->false_negative},
                        {"false_positive", truth->false_positive},
                        {"true_negative", truth->true_negative},
                        {"no_data", truth->no_data},
                        {"site_truly_safe", truth->site_truly_safe}};
    if (r.ok()) {
      t["site_truth_slope_deg"] = truth->site_truth.slope_rad * kRadToDeg;
      t["site_truth_roughness_m"] = truth->site_truth.roughness_m;
    }
    j["truth"] = t;
  }
  return j.dump(2) + "\n";
}

void WriteHdaProducts(const std::filesystem::path& dir, const HdaResult& r, const LandingFrame& L,
                      const HdaConfig& config, const HdaTruthScore* truth) {
  std::filesystem::create_directories(dir);
  const std::pair<const char*, const std::vector<float>*> maps[] = {{"hazard", &r.hazard},
                                                                    {"slope", &r.slope_deg},
                                                                    {"roughness", &r.roughness_m},
                                                                    {"cost", &r.cost}};
  for (const auto& [name, values] : maps) {
    DemWriteOptions opt;
    opt.metadata["TRNSIM_QUANTITY"] = name;
    WriteDem(ToGeoRaster(r.elevation, *values, L), dir / (std::string(name) + ".tif"), opt);
  }
  WriteHazardPng(dir / "hazard.png", r, config.vehicle.footprint_diameter_m);
  WriteFileAtomically(dir / "result.json", MakeHdaResultJson(r, L, config, truth));
}

}  // namespace trnsim

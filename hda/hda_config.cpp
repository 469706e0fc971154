// Configuration of the hazard detection and avoidance (hda/hda.h).

#include <fmt/format.h>

#include <cmath>

#include "core/errors.h"
#include "hda/hda.h"

namespace trnsim {

HdaVehicleConfig LoadHdaVehicleConfig(const ConfigNode& vehicle_root) {
  HdaVehicleConfig v;
  if (!vehicle_root.Has("hda")) {
    vehicle_root.MarkUsed("hda");
    return v;
  }
  const ConfigNode n = vehicle_root.Child("hda");
  if (!n.IsMap()) vehicle_root.Fail("hda", "expected a mapping");
  n.Read("footprint_diameter_m", &v.footprint_diameter_m);
  n.ReadDegrees("max_slope_deg", &v.max_slope_rad);
  n.Read("max_roughness_m", &v.max_roughness_m);
  n.CheckRange("footprint_diameter_m", v.footprint_diameter_m, 0.0, 100.0, true, false);
  n.CheckRange("max_slope_deg", v.max_slope_rad * kRadToDeg, 0.0, 45.0, true, false);
  n.CheckRange("max_roughness_m", v.max_roughness_m, 0.0, 10.0, true, false);
  n.Finish();
  return v;
}

void HdaConfig::Validate() const {
  auto fail = [](const char* key, const std::string& msg) { throw ConfigError("", 0, key, msg); };
  if (!(vehicle.footprint_diameter_m > 0.0))
    fail("footprint_diameter_m", "the footprint diameter must be positive");
  if (!(vehicle.max_slope_rad > 0.0)) fail("max_slope_deg", "must be positive");
  if (!(vehicle.max_roughness_m > 0.0)) fail("max_roughness_m", "must be positive");
  if (!(grid_resolution_m >= 0.02 && grid_resolution_m <= 1.0))
    fail("grid_resolution_m", fmt::format("must lie in [0.02, 1] m, got {}", grid_resolution_m));
  if (!(max_region_size_m > 2.0 * vehicle.footprint_diameter_m))
    fail("max_region_size_m", "must exceed twice the footprint diameter");
  if (max_region_size_m / grid_resolution_m > 20000.0)
    fail("max_region_size_m", "more than 20000 cells across");
  if (!(voxel_leaf_m >= 0.0 && voxel_leaf_m <= grid_resolution_m))
    fail("voxel_leaf_m", "must lie in [0, grid_resolution_m]");
  if (!(max_fill_gap_m >= 0.0 && max_fill_gap_m <= 2.0 * vehicle.max_roughness_m + 1e-9))
    fail("max_fill_gap_m", "must lie in [0, 2 max_roughness_m]: a wider gap can hide a hazard");
  if (outlier_neighbours < 0 || outlier_neighbours > 100)
    fail("outlier_neighbours", "must lie in [0, 100]");
  if (!(outlier_stddev > 0.0)) fail("outlier_stddev", "must be positive");
  if (!(roughness_margin_m >= 0.0 && roughness_margin_m < vehicle.max_roughness_m))
    fail("roughness_margin_m", "must lie in [0, max_roughness_m)");
  if (!(slope_margin_rad >= 0.0 && slope_margin_rad < vehicle.max_slope_rad))
    fail("slope_margin_deg", "must lie in [0, max_slope_deg)");
  if (!(site_margin_m >= 0.0)) fail("site_margin_m", "must be >= 0");
  if (!(max_divert_m > 0.0)) fail("max_divert_m", "must be positive");
  for (auto [key, w] :
       {std::pair{"w_slope", w_slope}, std::pair{"w_roughness", w_roughness},
        std::pair{"w_clearance", w_clearance}, std::pair{"w_distance", w_distance}}) {
    if (!(w >= 0.0) || !std::isfinite(w)) fail(key, "a weight must be finite and >= 0");
  }
  if (max_site_checks < 1) fail("max_site_checks", "must be >= 1");
}

HdaConfig LoadHdaConfig(const ConfigNode& node, const HdaVehicleConfig& vehicle) {
  HdaConfig c;
  c.vehicle = vehicle;
  node.Read("grid_resolution_m", &c.grid_resolution_m);
  node.Read("max_region_size_m", &c.max_region_size_m);
  node.Read("voxel_leaf_m", &c.voxel_leaf_m);
  node.Read("max_fill_gap_m", &c.max_fill_gap_m);
  node.Read("outlier_neighbours", &c.outlier_neighbours);
  node.Read("outlier_stddev", &c.outlier_stddev);
  if (node.Has("outlier_method")) {
    std::string m;
    node.Read("outlier_method", &m);
    try {
      c.outlier_method = StringToOutlierMethod(m);
    } catch (const ConfigError& e) {
      node.Fail("outlier_method", e.message());
    }
  }
  node.Read("roughness_margin_m", &c.roughness_margin_m);
  node.ReadDegrees("slope_margin_deg", &c.slope_margin_rad);
  node.Read("site_margin_m", &c.site_margin_m);
  node.Read("max_divert_m", &c.max_divert_m);
  node.Read("w_slope", &c.w_slope);
  node.Read("w_roughness", &c.w_roughness);
  node.Read("w_clearance", &c.w_clearance);
  node.Read("w_distance", &c.w_distance);
  node.Read("max_site_checks", &c.max_site_checks);
  try {
    c.Validate();
  } catch (const ConfigError& e) {
    node.Fail(e.key(), e.message());
  }
  node.Finish();
  return c;
}

std::string OutlierMethodToString(OutlierMethod m) {
  return m == OutlierMethod::kPcl ? "pcl" : "grid";
}

OutlierMethod StringToOutlierMethod(std::string_view name) {
  if (name == "grid") return OutlierMethod::kGrid;
  if (name == "pcl") return OutlierMethod::kPcl;
  throw ConfigError("", 0, "outlier_method",
                    fmt::format("unknown outlier method '{}' (grid|pcl)", name));
}

std::string HdaStatusToString(HdaStatus s) {
  switch (s) {
    case HdaStatus::kOk:
      return "ok";
    case HdaStatus::kFailed:
      return "failed";
  }
  return "failed";
}

HdaStatus StringToHdaStatus(std::string_view name) {
  if (name == "ok") return HdaStatus::kOk;
  if (name == "failed") return HdaStatus::kFailed;
  throw ConfigError("", 0, "status", fmt::format("unknown HDA status '{}' (ok|failed)", name));
}

std::string HdaResult::BriefReport() const {
  if (!ok()) {
    return fmt::format("HDA failed: {} ({} frames, {} points, hazard fraction {:.3f})", reason,
                       frames_used, points_filtered, hazard_fraction);
  }
  return fmt::format(
      "HDA ok: site E {:.2f} N {:.2f} m ({:.1f} m from the target), slope {:.2f} deg, roughness "
      "{:.3f} m; {} frames, {} points, {}x{} cells of {:.2f} m, hazard fraction {:.3f}",
      site_en_m.x(), site_en_m.y(), (site_en_m - target_en_m).norm(), site.slope_rad * kRadToDeg,
      site.roughness_m, frames_used, points_filtered, elevation.cols, elevation.rows,
      elevation.resolution_m, hazard_fraction);
}

}  // namespace trnsim

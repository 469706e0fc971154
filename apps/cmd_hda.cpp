// trnsim hda: a hazard map and a safe landing site from flash-LIDAR frames.
//
//   trnsim hda --frames DIR1,DIR2,... --vehicle lsam|robotic|PATH.yaml
//              [--site=LAT,LON] [--truth-dem DEM.tif] --out OUT
//
// Each DIR is a `trnsim lidar` frame folder (cloud_M.pcd, frame.json). The
// landing frame is the one at --site, by default the first frame's site (its
// frame.json `site`; a frame of a run has none: then the point on the
// ellipsoid below the first frame's sensor). The target is L's origin. The
// vehicle's `hda` block (footprint_diameter_m, max_slope_deg,
// max_roughness_m; hda/hda.h) sets the tolerances; `lsam` and `robotic` name
// data/vehicles/*.yaml. Outputs: sim/hda_products.h. With --truth-dem the
// DEM's heights at the same cells score the map (result.json `truth`).
// Exit 0 for `ok` and `failed`; bad input is one line and exit 2.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "apps/hda_frame_json.h"
#include "core/config.h"
#include "core/errors.h"
#include "core/output.h"
#include "env/dem.h"
#include "hda/hda.h"
#include "sensors/lidar_io.h"
#include "sim/hda_products.h"
#include "sim/vehicle.h"

namespace trnsim::apps {

namespace {

namespace fs = std::filesystem;

struct HdaArgs {
  std::string frames;
  std::string vehicle;
  std::string site;
  std::string truth_dem;
  std::string out;
};

fs::path ResolveVehicle(const std::string& name) {
  if (name == "lsam" || name == "robotic") {
    const fs::path rel = fs::path("data/vehicles") / (name + ".yaml");
    if (fs::exists(rel)) return rel;
    const fs::path src = fs::path(TRNSIM_DATA_DIR) / "vehicles" / (name + ".yaml");
    if (fs::exists(src)) return src;
    throw UsageError(fmt::format("--vehicle {}: {} not found", name, rel.string()));
  }
  if (!fs::is_regular_file(name)) {
    throw UsageError(
        fmt::format("--vehicle '{}': unknown vehicle (lsam, robotic or a vehicle YAML)", name));
  }
  return name;
}

struct LoadedFrame {
  HdaFrame frame;
  std::optional<Eigen::Vector2d> site_deg;
};

LoadedFrame LoadFrame(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw DataError(dir, "no such frame folder");
  const fs::path json_path = dir / "frame.json";
  const fs::path cloud_path = dir / "cloud_M.pcd";
  if (!fs::is_regular_file(json_path)) throw DataError(dir, "not a frame folder (no frame.json)");
  if (!fs::is_regular_file(cloud_path)) throw DataError(dir, "not a frame folder (no cloud_M.pcd)");
  LoadedFrame f;
  const HdaFrameJson sidecar = ParseHdaFrameJson(ReadTextFile(json_path), json_path);
  f.frame.X_MS = sidecar.X_MS;
  f.site_deg = sidecar.site_deg;
  const PointCloudFile pc = ReadPcd(cloud_path);
  int ix = -1, iy = -1, iz = -1;
  for (size_t k = 0; k < pc.fields.size(); ++k) {
    if (pc.fields[k] == "x") ix = static_cast<int>(k);
    if (pc.fields[k] == "y") iy = static_cast<int>(k);
    if (pc.fields[k] == "z") iz = static_cast<int>(k);
  }
  if (ix < 0 || iy < 0 || iz < 0) throw DataError(cloud_path, "the cloud has no x y z fields");
  if (pc.points.empty()) throw DataError(cloud_path, "the cloud has no points");
  f.frame.points_M.reserve(pc.points.size());
  for (const auto& p : pc.points) f.frame.points_M.emplace_back(p[ix], p[iy], p[iz]);
  return f;
}

void RunHda(const HdaArgs& a) {
  std::vector<std::string> dirs;
  {
    std::string item;
    std::stringstream ss(a.frames);
    while (std::getline(ss, item, ',')) {
      if (!item.empty()) dirs.push_back(item);
    }
  }
  if (dirs.empty()) throw UsageError("--frames: give at least one frame folder");
  const fs::path vehicle_path = ResolveVehicle(a.vehicle);
  const HdaVehicleConfig vehicle = LoadVehicleFile(vehicle_path).hda;
  HdaConfig config;
  config.vehicle = vehicle;
  try {
    config.Validate();
  } catch (const ConfigError& e) {
    throw ConfigError(vehicle_path.string(), 0, "hda." + e.key(), e.message());
  }
  std::vector<HdaFrame> frames;
  std::optional<Eigen::Vector2d> first_site;
  for (const std::string& d : dirs) {
    LoadedFrame f = LoadFrame(d);
    if (frames.empty()) first_site = f.site_deg;
    frames.push_back(std::move(f.frame));
  }
  double lat = 0.0, lon = 0.0;
  if (!a.site.empty()) {
    const std::vector<double> ll = ParseNumbers(a.site, "--site", 2);
    if (std::abs(ll[0]) > 90)
      throw UsageError(fmt::format("--site '{}': latitude beyond +-90 deg", a.site));
    lat = ll[0] * kDegToRad;
    lon = WrapLongitude(ll[1] * kDegToRad);
  } else if (first_site) {
    lat = first_site->x() * kDegToRad;
    lon = WrapLongitude(first_site->y() * kDegToRad);
  } else {
    const Geodetic g = Ellipsoid::Moon().CalcGeodetic(frames.front().X_MS.translation());
    lat = g.lat_rad;
    lon = g.lon_rad;
  }
  const LandingFrame L(lat, lon);
  spdlog::info(
      "hda: {} frames, landing frame at ({:.6f}, {:.6f}) deg, footprint {:.1f} m, "
      "limits {:.2f} m / {:.1f} deg",
      frames.size(), lat * kRadToDeg, lon * kRadToDeg, vehicle.footprint_diameter_m,
      vehicle.max_roughness_m, vehicle.max_slope_rad * kRadToDeg);
  const HdaResult r = CalcHazardMap(frames, L, config);
  spdlog::info("{}", r.BriefReport());
  std::optional<HdaTruthScore> truth;
  if (!a.truth_dem.empty()) {
    const std::unique_ptr<RasterTerrain> dem = LoadDem(a.truth_dem);
    const ElevationGrid tg = SampleElevationGrid(*dem, L, r.elevation);
    truth = ScoreAgainstTruth(r, tg, config);
    spdlog::info(
        "hda: truth: false-negative rate {:.4f}, false-positive rate {:.4f}{}",
        truth->false_negative_rate, truth->false_positive_rate,
        r.ok() ? (truth->site_truly_safe ? ", site truly safe" : ", site NOT truly safe") : "");
  }
  WriteHdaProducts(a.out, r, L, config, truth ? &*truth : nullptr);
  std::printf("%s\n", (fs::path(a.out) / "result.json").c_str());
}

}  // namespace

void AddHdaCommand(CliCommand& app) {
  auto args = std::make_shared<HdaArgs>();
  CliCommand* cmd =
      app.add_subcommand("hda", "Hazard map and safe landing site from flash-LIDAR frames (PCL)");
  cmd->add_option("--frames", args->frames,
                  "Frame folders of `trnsim lidar` (cloud_M.pcd, frame.json), comma separated")
      ->required();
  cmd->add_option("--vehicle", args->vehicle, "lsam, robotic or a vehicle YAML (its hda block)")
      ->required();
  cmd->add_option(
      "--site", args->site,
      "Landing-frame origin and target LAT,LON [deg] (default: the first frame's site)");
  cmd->add_option("--truth-dem", args->truth_dem, "Truth DEM to score the map against")
      ->check_existing_file();
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->callback([args] { RunHda(*args); });
}

}  // namespace trnsim::apps

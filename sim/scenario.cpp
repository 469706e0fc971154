#include "sim/scenario.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "core/errors.h"
#include "core/output.h"
#include "sim/dispersion.h"

namespace trnsim {
namespace {

constexpr const char* kEmbeddedNominal =
    R"YAML(# Embedded nominal LSAM descent (trnsim run with no scenario).
name: nominal_lsam_embedded
seed: 1
nav: {mode: perfect}
vehicle:
  name: LSAM
  mass_kg: 42284
  propellant_kg: 17399
  main_engine: {count: 4, thrust_n: 66700, isp_s: 440, throttle_min: 0.10, throttle_max: 1.0}
  rcs: {count: 16, thrust_n: 445, isp_s: 317}
site: {lat_deg: 0.0, lon_deg: 23.5}
gravity: {model: builtin}
terrain:
  base: ellipsoid
  layers:
    - procedural:
        size_m: [24000, 24000]
        resolution_m: 30
        seed: 20261212
        roughness: {rms_m: 2.0, reference_scale_m: 2000}
      interpolation: bicubic
    - detail:
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.1
        seed: 20261216
        craters: {d_max_m: 120}
        rocks: {k: 0.02, d_max_m: 2.0}
        roughness: {rms_m: 0.15, reference_scale_m: 60, hurst: 0.8}
        cache_mb: 512
orbit: {altitude_m: 100000, initial_phase_deg: 240}
deorbit: {burn: impulsive, delta_v_mps: 18}
pdi: {altitude_m: 19300}
sensors:
  altimeter: {rate_hz: 5}
  velocimeter: {rate_hz: 5}
output: {rate_hz: 1, terrain_map_half_width_m: 12000, terrain_map_points: 97}
reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}   # REFERENCE.md (LSAM)
)YAML";

}  // namespace

const char* EmbeddedNominalScenarioYaml() { return kEmbeddedNominal; }

ScenarioConfig LoadScenario(const ConfigNode& root) {
  ScenarioConfig s;
  s.source = root.file();
  root.Read("name", &s.name);
  root.Read("seed", &s.seed);
  root.Read("run_index", &s.run_index);
  {
    const ConfigNode n = root.Child("nav");
    std::string mode = NavModeToString(s.nav_mode);
    n.Read("mode", &mode);
    if (!StringToNavMode(mode, &s.nav_mode)) {
      n.Fail("mode", "unknown navigation mode '" + mode + "' (perfect, filter)");
    }
    s.nav_filter = LoadNavFilterConfig(n);  // nav/nav_filter.h (the filter's keys)
    n.Finish();
  }
  {
    const ConfigNode m = root.Child("onboard_map");
    if (m.Has("dem")) m.ReadPath("dem", &s.onboard_map.dem);
    m.Read("spacing_m", &s.onboard_map.spacing_m);
    m.Read("bias_sigma_m", &s.onboard_map.bias_sigma_m);
    m.Read("noise_sigma_m", &s.onboard_map.noise_sigma_m);
    m.CheckRange("spacing_m", s.onboard_map.spacing_m, 0.0, 1.0e5);
    m.CheckRange("bias_sigma_m", s.onboard_map.bias_sigma_m, 0.0, 1.0e4);
    m.CheckRange("noise_sigma_m", s.onboard_map.noise_sigma_m, 0.0, 1.0e4);
    if (!s.onboard_map.dem.empty() &&
        (m.Has("spacing_m") || m.Has("bias_sigma_m") || m.Has("noise_sigma_m"))) {
      m.Fail("dem", "a DEM onboard map takes no spacing_m, bias_sigma_m or noise_sigma_m");
    }
    m.Finish();
  }
  if (root.Has("divert")) {
    const ConfigNode d = root.Child("divert");
    DivertRequest r;
    d.Require("site_en_m");
    std::vector<double> en;
    d.Read("site_en_m", &en);
    if (en.size() != 2) d.Fail("site_en_m", "expected [east_m, north_m]");
    r.site_en_L = Eigen::Vector2d(en[0], en[1]);
    d.Read("at_height_m", &r.at_height_m);
    d.CheckPositive("at_height_m", r.at_height_m);
    d.Finish();
    s.divert = r;
  } else {
    root.MarkUsed("divert");
  }
  if (root.Has("faults")) {
    s.faults = LoadFaultConfig(root.Child("faults"));
  } else {
    root.MarkUsed("faults");
  }
  // Vehicle: a path or an inline mapping.
  root.Require("vehicle");
  {
    std::string dummy;
    bool inline_map = false;
    try {
      root.Child("vehicle");
      inline_map = true;
    } catch (const ConfigError&) {
      inline_map = false;
    }
    if (inline_map) {
      s.vehicle = LoadVehicleConfig(root.Child("vehicle"));
    } else {
      root.ReadPath("vehicle", &s.vehicle_path);
      if (!PathExists(s.vehicle_path)) {
        root.Fail("vehicle", "vehicle file " + s.vehicle_path.string() + " does not exist");
      }
      s.vehicle = LoadVehicleFile(s.vehicle_path);
    }
  }
  // Site.
  root.Require("site");
  {
    const ConfigNode site = root.Child("site");
    site.ReadDegreesRequired("lat_deg", &s.site_lat_rad);
    site.ReadDegreesRequired("lon_deg", &s.site_lon_rad);
    // The poles themselves have no east or north (the landing frame's axes).
    site.CheckRange("lat_deg", s.site_lat_rad * kRadToDeg, -89.9, 89.9);
    site.CheckRange("lon_deg", s.site_lon_rad * kRadToDeg, -360.0, 360.0);
    site.Finish();
    s.site_lon_rad = WrapLongitude(s.site_lon_rad);
  }
  // Gravity.
  {
    const ConfigNode g = root.Child("gravity");
    std::string model = s.gravity.spec;
    g.Read("model", &model);
    if (model == "point-mass" || model == "builtin") {
      s.gravity.spec = model;
    } else {
      std::filesystem::path p;
      g.ReadPath("model", &p);
      if (!PathExists(p)) {
        g.Fail("model",
               "gravity file " + p.string() +
                   " does not exist (the real data lives in ../shared/data/moon beside the "
                   "repository; see README)");
      }
      s.gravity.spec = p.string();
    }
    g.Read("degree", &s.gravity.degree);
    g.Read("targeting_degree", &s.gravity.targeting_degree);
    g.CheckRange("degree", s.gravity.degree, -1, 2000);
    g.CheckRange("targeting_degree", s.gravity.targeting_degree, 0, 2000);
    g.Finish();
  }
  // Terrain (the stack's own loader); procedural layers default to the site.
  if (root.Has("terrain")) {
    const ConfigNode t = root.Child("terrain");
    std::vector<bool> own_site;
    for (const ConfigNode& layer : t.Sequence("layers")) {
      own_site.push_back(!layer.Has("procedural") ||
                         layer.Child("procedural").Has("site_lat_deg") ||
                         layer.Child("procedural").Has("site_lon_deg"));
    }
    s.terrain = LoadTerrainStackConfig(t, true, s.site_lat_rad, s.site_lon_rad);
    if (s.terrain.has_site) {
      if (std::abs(s.terrain.site_lat_rad - s.site_lat_rad) > 1e-12 ||
          std::abs(WrapLongitude(s.terrain.site_lon_rad - s.site_lon_rad)) > 1e-12) {
        t.Fail("site", "terrain.site differs from the scenario's site (omit terrain.site)");
      }
    }
    s.terrain.has_site = true;
    s.terrain.site_lat_rad = s.site_lat_rad;
    s.terrain.site_lon_rad = s.site_lon_rad;
    for (size_t i = 0; i < s.terrain.layers.size() && i < own_site.size(); ++i) {
      auto& l = s.terrain.layers[i];
      if (l.kind == TerrainLayerConfig::Kind::kProcedural && !own_site[i]) {
        l.procedural.site_lat_rad = s.site_lat_rad;
        l.procedural.site_lon_rad = s.site_lon_rad;
      }
    }
  } else {
    root.MarkUsed("terrain");
    s.terrain.has_site = true;
    s.terrain.site_lat_rad = s.site_lat_rad;
    s.terrain.site_lon_rad = s.site_lon_rad;
  }
  // Orbit and de-orbit.
  {
    const ConfigNode o = root.Child("orbit");
    o.Read("altitude_m", &s.orbit.altitude_m);
    o.ReadDegrees("initial_phase_deg", &s.orbit.initial_phase_rad);
    o.CheckRange("altitude_m", s.orbit.altitude_m, 20000.0, 2000000.0);
    o.CheckRange("initial_phase_deg", s.orbit.initial_phase_rad * kRadToDeg, 200.0, 720.0);
    o.Finish();
  }
  {
    const ConfigNode d = root.Child("deorbit");
    std::string burn = BurnModelToString(s.flight.burn_model);
    d.Read("burn", &burn);
    try {
      s.flight.burn_model = StringToBurnModel(burn);
    } catch (const std::invalid_argument& e) {
      d.Fail("burn", e.what());
    }
    d.Read("delta_v_mps", &s.deorbit_delta_v_mps);
    d.CheckRange("delta_v_mps", s.deorbit_delta_v_mps, 0.0, 500.0, true);
    d.Finish();
  }
  {
    const ConfigNode p = root.Child("pdi");
    p.Read("altitude_m", &s.flight.pdi_altitude_m);
    p.CheckRange("altitude_m", s.flight.pdi_altitude_m, 2000.0, 100000.0);
    p.Finish();
  }
  s.guidance = LoadDescentGuidanceConfig(root.Child("guidance"));
  s.targeting = LoadTargetingConfig(root.Child("targeting"));
  if (s.targeting.periapsis_altitude_m >= s.flight.pdi_altitude_m) {
    root.Child("targeting")
        .Fail("periapsis_altitude_m",
              fmt::format("must be below the PDI altitude ({} m) so that PDI happens",
                          s.flight.pdi_altitude_m));
  }
  if (s.flight.pdi_altitude_m >= s.orbit.altitude_m) {
    root.Child("pdi").Fail("altitude_m", "PDI altitude must be below the orbit altitude");
  }
  if (root.Has("sensors")) {
    s.sensors = root.Child("sensors");
    if (!s.sensors->IsMap() || s.sensors->Keys().empty()) {
      root.Fail("sensors",
                "expected a mapping of at least one sensor (name: {...}); omit the key for none");
    }
  } else {
    root.MarkUsed("sensors");
  }
  if (s.nav_mode == NavMode::kFilter) {
    // The filter propagates on the IMU: a scenario without one cannot fly it.
    bool imu = false;
    if (s.sensors) {
      for (const std::string& key : s.sensors->Keys()) {
        std::string type = key;
        s.sensors->FindScalar(key + ".type", &type);
        imu |= type == "imu";
      }
    }
    if (!imu) {
      root.Child("nav").Fail("mode",
                             "mode 'filter' propagates on the IMU: add an imu under sensors:");
    }
  }
  if (root.Has("hda")) {
    s.hda = root.Child("hda");
  } else {
    root.MarkUsed("hda");
  }
  {
    const ConfigNode o = root.Child("output");
    o.Read("rate_hz", &s.output.rate_hz);
    o.Read("terrain_map_half_width_m", &s.output.terrain_map_half_width_m);
    o.Read("terrain_map_points", &s.output.terrain_map_points);
    o.CheckRange("rate_hz", s.output.rate_hz, 0.001, 1000.0);
    o.CheckPositive("terrain_map_half_width_m", s.output.terrain_map_half_width_m);
    o.CheckRange("terrain_map_points", s.output.terrain_map_points, 2, 4001);
    o.Finish();
    s.flight.output_rate_hz = s.output.rate_hz;
  }
  {
    const ConfigNode l = root.Child("limits");
    l.Read("max_flight_time_s", &s.flight.max_flight_time_s);
    l.Read("max_touchdown_vertical_speed_mps", &s.flight.max_touchdown_vertical_speed_mps);
    l.Read("max_touchdown_horizontal_speed_mps", &s.flight.max_touchdown_horizontal_speed_mps);
    l.CheckPositive("max_flight_time_s", s.flight.max_flight_time_s);
    l.CheckPositive("max_touchdown_vertical_speed_mps", s.flight.max_touchdown_vertical_speed_mps);
    l.CheckPositive("max_touchdown_horizontal_speed_mps",
                    s.flight.max_touchdown_horizontal_speed_mps);
    l.Finish();
  }
  if (root.Has("reference")) {
    const ConfigNode r = root.Child("reference");
    ReferenceValues ref;
    for (const char* key : {"landed_mass_kg", "descent_propellant_kg"}) {
      if (!r.Has(key)) continue;
      double v = 0.0;
      r.Read(key, &v);
      r.CheckPositive(key, v);
      (std::string(key) == "landed_mass_kg" ? ref.landed_mass_kg : ref.descent_propellant_kg) = v;
    }
    r.Finish();
    s.reference = ref;
  } else {
    root.MarkUsed("reference");
  }
  // Monte Carlo dispersions (sim/dispersion.h): checked here, drawn by
  // `trnsim mc`; a single run flies the nominal scenario.
  (void)LoadDispersions(root);
  root.Finish();
  return s;
}

ScenarioConfig LoadScenarioFile(const std::filesystem::path& path) {
  return LoadScenario(ConfigNode::LoadFile(path));
}

ScenarioConfig LoadEmbeddedNominalScenario() {
  return LoadScenario(ConfigNode::LoadString(kEmbeddedNominal, "<embedded nominal scenario>", "."));
}

namespace {

// Degrees that read back (ConfigNode::ReadDegrees: deg * pi / 180) as exactly
// `rad`: the shortest decimal near rad * 180 / pi that does, so that a
// resolved config replays bit for bit.
std::string FormatDegrees(double rad) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const double d0 = rad / kDeg;
  std::vector<double> candidates = {d0};
  double up = d0, down = d0;
  for (int k = 0; k < 4; ++k) {
    candidates.push_back(up = std::nextafter(up, 1e300));
    candidates.push_back(down = std::nextafter(down, -1e300));
  }
  for (int digits = 15; digits <= 17; ++digits) {
    for (double d : candidates) {
      const std::string text = fmt::format("{:.{}g}", d, digits);
      if (std::strtod(text.c_str(), nullptr) * kDeg == rad) return text;
    }
  }
  return FormatDouble(d0);
}

std::string Quoted(const std::filesystem::path& p) { return "\"" + p.string() + "\""; }

std::string FormatDemOptions(const DemConfig& d) {
  std::string out = fmt::format("interpolation: {}, ", InterpolationToString(d.interpolation));
  if (d.reference_auto) {
    out += "reference: auto";
  } else {
    out += "reference: " + ReferenceKindToString(d.reference.kind);
    if (d.reference.kind == ReferenceSurface::Kind::kSphere) {
      out += ", sphere_radius_m: " + FormatDouble(d.reference.equatorial_radius_m);
    } else if (d.reference.kind == ReferenceSurface::Kind::kEllipsoid) {
      out += ", ellipsoid_a_m: " + FormatDouble(d.reference.equatorial_radius_m) +
             ", ellipsoid_b_m: " + FormatDouble(d.reference.polar_radius_m);
    }
  }
  out += fmt::format(", values: {}, band: {}", DemValueKindToString(d.values), d.band);
  return out;
}

// The craters (with their explicit list when `with_list`), rocks and roughness.
std::string FormatFeatures(const CraterConfig& c, const RockConfig& r, const RoughnessConfig& g,
                           const std::string& indent, bool with_list) {
  std::string out = fmt::format(
      "{}craters: {{enabled: {}, sfd_k: {}, sfd_exponent: {}, d_min_m: {}, d_max_m: {}, "
      "degradation: {{model: {}, tau_max: {}, kappa_t_m2: {}}}",
      indent, c.enabled ? "true" : "false", FormatDouble(c.sfd_k), FormatDouble(c.sfd_exponent),
      FormatDouble(c.d_min_m), FormatDouble(c.d_max_m), DegradationModelToString(c.degradation),
      FormatDouble(c.tau_max), FormatDouble(c.kappa_t_m2));
  if (with_list) {
    out += ", list: [";
    for (size_t i = 0; i < c.list.size(); ++i) {
      const CraterSpec& k = c.list[i];
      out += fmt::format("{}{{x_m: {}, y_m: {}, diameter_m: {}, tau: {}}}", i ? ", " : "",
                         FormatDouble(k.x_m), FormatDouble(k.y_m), FormatDouble(k.diameter_m),
                         FormatDouble(k.tau));
    }
    out += "]";
  }
  out += "}\n";
  out += fmt::format(
      "{}rocks: {{enabled: {}, k: {}, d_min_m: {}, d_max_m: {}, height_ratio: {}, shape: {}}}\n",
      indent, r.enabled ? "true" : "false", FormatDouble(r.k), FormatDouble(r.d_min_m),
      FormatDouble(r.d_max_m), FormatDouble(r.height_ratio), RockShapeToString(r.shape));
  out += fmt::format(
      "{}roughness: {{enabled: {}, hurst: {}, rms_m: {}, reference_scale_m: {}, "
      "min_wavelength_m: {}}}\n",
      indent, g.enabled ? "true" : "false", FormatDouble(g.hurst), FormatDouble(g.rms_m),
      FormatDouble(g.reference_scale_m), FormatDouble(g.min_wavelength_m));
  return out;
}

std::string FormatProcedural(const ProceduralTerrainConfig& p, const std::string& indent) {
  std::string out;
  out += fmt::format("{}site_lat_deg: {}\n{}site_lon_deg: {}\n", indent,
                     FormatDegrees(p.site_lat_rad), indent, FormatDegrees(p.site_lon_rad));
  out += fmt::format("{}size_m: [{}, {}]\n{}resolution_m: {}\n{}base_height_m: {}\n{}seed: {}\n",
                     indent, FormatDouble(p.size_east_m), FormatDouble(p.size_north_m), indent,
                     FormatDouble(p.resolution_m), indent, FormatDouble(p.base_height_m), indent,
                     p.seed);
  return out + FormatFeatures(p.craters, p.rocks, p.roughness, indent, true);
}

std::string FormatDetail(const WorldDetailConfig& d, const std::string& indent) {
  std::string out;
  out += fmt::format("{}site_lat_deg: {}\n{}site_lon_deg: {}\n", indent,
                     FormatDegrees(d.site_lat_rad), indent, FormatDegrees(d.site_lon_rad));
  out += fmt::format(
      "{}center_m: [{}, {}]\n{}size_m: [{}, {}]\n{}finest_m: {}\n{}seed: {}\n{}cache_mb: {}\n"
      "{}blend_margin_m: {}\n",
      indent, FormatDouble(d.center_east_m), FormatDouble(d.center_north_m), indent,
      FormatDouble(d.size_east_m), FormatDouble(d.size_north_m), indent, FormatDouble(d.finest_m),
      indent, d.seed, indent, FormatDouble(d.cache_mb), indent, FormatDouble(d.blend_margin_m));
  const WorldAlbedoConfig& a = d.albedo;
  out += fmt::format(
      "{}albedo: {{regional: {}, regional_scale_m: {}, ejecta: {}, floor: {}, clamp: {}}}\n",
      indent, FormatDouble(a.regional), FormatDouble(a.regional_scale_m), FormatDouble(a.ejecta),
      FormatDouble(a.floor), FormatDouble(a.clamp));
  return out + FormatFeatures(d.craters, d.rocks, d.roughness, indent, false);
}

std::string FormatTerrain(const TerrainStackConfig& t) {
  std::string out = "terrain:\n";
  if (t.base) {
    out += "  base: {dem: " + Quoted(t.base->path) + ", " + FormatDemOptions(*t.base) + "}\n";
  } else {
    out += "  base: ellipsoid\n";
  }
  out += t.layers.empty() ? "  layers: []\n" : "  layers:\n";
  for (const TerrainLayerConfig& l : t.layers) {
    if (l.kind == TerrainLayerConfig::Kind::kProcedural) {
      out += "    - procedural:\n" + FormatProcedural(l.procedural, "        ");
      out += "      ";
      if (l.procedural_interpolation != Interpolation::kBilinear) {  // the default stays implicit
        out += "interpolation: " + InterpolationToString(l.procedural_interpolation) + "\n      ";
      }
    } else if (l.kind == TerrainLayerConfig::Kind::kDetail) {
      out += "    - detail:\n" + FormatDetail(l.detail, "        ");
      out += "      ";
    } else {
      out += "    - dem: " + Quoted(l.dem.path) + "\n";
      out += "      " + FormatDemOptions(l.dem) + "\n      ";
    }
    out += fmt::format("mode: {}\n      blend_margin_m: {}\n", BlendModeToString(l.options.mode),
                       FormatDouble(l.options.blend_margin_m));
  }
  return out;
}

}  // namespace

namespace {

// Appends "key:" and the YAML text `dump` indented by two spaces, line by line.
void AppendBlock(const std::string& key, const std::string& dump, std::string* out) {
  *out += key + ":\n";
  size_t pos = 0;
  while (pos < dump.size()) {
    const size_t nl = dump.find('\n', pos);
    *out += "  " + dump.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos) + "\n";
    if (nl == std::string::npos) break;
    pos = nl + 1;
  }
}

}  // namespace

std::string FormatResolvedScenario(const ScenarioConfig& s) {
  const auto& v = s.vehicle;
  const auto& g = s.guidance;
  const auto& t = s.targeting;
  std::string out;
  out += fmt::format("# Resolved configuration of {} (every value, defaults included)\n", s.source);
  out += fmt::format("name: {}\nseed: {}\nrun_index: {}\n", s.name, s.seed, s.run_index);
  if (s.nav_mode == NavMode::kFilter) {
    out += "nav: {mode: filter, " + FormatNavFilterConfig(s.nav_filter) + "}\n";
  } else {
    out += fmt::format("nav: {{mode: {}}}\n", NavModeToString(s.nav_mode));
  }
  if (s.onboard_map.dem.empty()) {
    out +=
        fmt::format("onboard_map: {{spacing_m: {}, bias_sigma_m: {}, noise_sigma_m: {}}}\n",
                    FormatDouble(s.onboard_map.spacing_m), FormatDouble(s.onboard_map.bias_sigma_m),
                    FormatDouble(s.onboard_map.noise_sigma_m));
  } else {
    out += fmt::format("onboard_map: {{dem: \"{}\"}}\n", s.onboard_map.dem.string());
  }
  if (s.divert) {
    out += fmt::format("divert: {{at_height_m: {}, site_en_m: [{}, {}]}}\n",
                       FormatDouble(s.divert->at_height_m), FormatDouble(s.divert->site_en_L.x()),
                       FormatDouble(s.divert->site_en_L.y()));
  }
  out += fmt::format(
      "vehicle:\n  name: {}\n  mass_kg: {}\n  propellant_kg: {}\n  main_engine: {{count: {}, "
      "thrust_n: {}, "
      "isp_s: {}, throttle_min: {}, throttle_max: {}}}\n",
      v.name, FormatDouble(v.mass_kg), FormatDouble(v.propellant_kg), v.main_engine.count,
      FormatDouble(v.main_engine.thrust_n), FormatDouble(v.main_engine.isp_s),
      FormatDouble(v.main_engine.throttle_min), FormatDouble(v.main_engine.throttle_max));
  if (v.has_rcs) {
    out += fmt::format("  rcs: {{count: {}, thrust_n: {}, isp_s: {}}}\n", v.rcs.count,
                       FormatDouble(v.rcs.thrust_n), FormatDouble(v.rcs.isp_s));
  }
  if (s.hda) {  // the hazard tolerances matter to runs with hazard detection only
    out +=
        fmt::format("  hda: {{footprint_diameter_m: {}, max_slope_deg: {}, max_roughness_m: {}}}\n",
                    FormatDouble(v.hda.footprint_diameter_m), FormatDegrees(v.hda.max_slope_rad),
                    FormatDouble(v.hda.max_roughness_m));
  }
  out += fmt::format("site: {{lat_deg: {}, lon_deg: {}}}\n", FormatDegrees(s.site_lat_rad),
                     FormatDegrees(s.site_lon_rad));
  out += fmt::format("gravity: {{model: \"{}\", degree: {}, targeting_degree: {}}}\n",
                     s.gravity.spec, s.gravity.degree, s.gravity.targeting_degree);
  out += FormatTerrain(s.terrain);
  out += fmt::format("orbit: {{altitude_m: {}, initial_phase_deg: {}}}\n",
                     FormatDouble(s.orbit.altitude_m), FormatDegrees(s.orbit.initial_phase_rad));
  out += fmt::format("deorbit: {{burn: {}, delta_v_mps: {}}}\n",
                     BurnModelToString(s.flight.burn_model), FormatDouble(s.deorbit_delta_v_mps));
  out += fmt::format("pdi: {{altitude_m: {}}}\n", FormatDouble(s.flight.pdi_altitude_m));
  out += fmt::format("guidance:\n  rate_hz: {}\n  freeze_tgo_s: {}\n", FormatDouble(g.rate_hz),
                     FormatDouble(g.freeze_tgo_s));
  out += fmt::format(
      "  approach: {{gate_height_m: {}, gate_range_m: {}, duration_s: {}, azimuth_deg: {}}}\n",
      FormatDouble(g.approach.gate_height_m), FormatDouble(g.approach.gate_range_m),
      FormatDouble(g.approach.duration_s), FormatDegrees(g.approach.azimuth_rad));
  const auto& vd = g.vertical_descent;
  out += fmt::format(
      "  vertical_descent: {{start_height_m: {}, deceleration_mps2: {}, touchdown_speed_mps: {}, "
      "touchdown_detection: {}, cutoff_height_m: {}, velocity_gain_per_s: {}, "
      "horizontal_bandwidth_radps: {}, horizontal_damping: {}}}\n",
      FormatDouble(vd.start_height_m), FormatDouble(vd.deceleration_mps2),
      FormatDouble(vd.touchdown_speed_mps), TouchdownDetectionToString(vd.touchdown_detection),
      FormatDouble(vd.cutoff_height_m), FormatDouble(vd.velocity_gain_per_s),
      FormatDouble(vd.horizontal_bandwidth_radps), FormatDouble(vd.horizontal_damping));
  out += fmt::format(
      "targeting:\n  periapsis_altitude_m: {}\n  solve_delta_v: {}\n  ignition_throttle: {}\n"
      "  peak_throttle: {}\n  max_braking_throttle: {}\n  max_iterations: {}\n"
      "  periapsis_tolerance_m: {}\n  throttle_tolerance: {}\n"
      "  max_gate_position_error_m: {}\n  max_gate_velocity_error_mps: {}\n  optimize_propellant: "
      "{}\n"
      "  optimize_max_throttle: {}\n  optimize_min_ignition_throttle: {}\n  optimize_iterations: "
      "{}\n"
      "  scan_start_fraction: {}\n  scan_growth: {}\n",
      FormatDouble(t.periapsis_altitude_m), t.solve_delta_v ? "true" : "false",
      FormatDouble(t.ignition_throttle), FormatDouble(t.peak_throttle),
      FormatDouble(t.max_braking_throttle), t.max_iterations, FormatDouble(t.periapsis_tolerance_m),
      FormatDouble(t.throttle_tolerance), FormatDouble(t.max_gate_position_error_m),
      FormatDouble(t.max_gate_velocity_error_mps), t.optimize_propellant ? "true" : "false",
      FormatDouble(t.optimize_max_throttle), FormatDouble(t.optimize_min_ignition_throttle),
      t.optimize_iterations, FormatDouble(t.scan_start_fraction), FormatDouble(t.scan_growth));
  if (s.hda) {
    AppendBlock("hda", s.hda->Dump(), &out);
  }
  if (s.sensors) {
    AppendBlock("sensors", s.sensors->DumpResolvingFilePaths(), &out);  // sensor files, absolute
  }
  out +=
      fmt::format("output: {{rate_hz: {}, terrain_map_half_width_m: {}, terrain_map_points: {}}}\n",
                  FormatDouble(s.output.rate_hz), FormatDouble(s.output.terrain_map_half_width_m),
                  s.output.terrain_map_points);
  out += fmt::format(
      "limits: {{max_flight_time_s: {}, max_touchdown_vertical_speed_mps: {}, "
      "max_touchdown_horizontal_speed_mps: {}}}\n",
      FormatDouble(s.flight.max_flight_time_s),
      FormatDouble(s.flight.max_touchdown_vertical_speed_mps),
      FormatDouble(s.flight.max_touchdown_horizontal_speed_mps));
  out += FormatFaultConfig(s.faults);
  if (s.reference) {
    std::string fields;
    if (s.reference->landed_mass_kg) {
      fields += "landed_mass_kg: " + FormatDouble(*s.reference->landed_mass_kg);
    }
    if (s.reference->descent_propellant_kg) {
      fields += std::string(fields.empty() ? "" : ", ") +
                "descent_propellant_kg: " + FormatDouble(*s.reference->descent_propellant_kg);
    }
    out += "reference: {" + fields + "}\n";
  }
  return out;
}

}  // namespace trnsim

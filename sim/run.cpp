#include "sim/run.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "core/errors.h"
#include "core/log.h"
#include "core/output.h"
#include "env/dem.h"
#include "env/gravity.h"
#include "env/onboard_map.h"
#include "nav/nav_filter.h"
#include "nav/reacquire.h"
#include "nav/smoother.h"
#include "render/embree_scene.h"
#include "render/ray_march.h"
#include "render/terrain_map.h"
#include "sim/hda_model.h"
#include "sim/hda_products.h"
#include "sim/nav_tee.h"
#include "sim/scheduler.h"

namespace trnsim {
namespace {

// Over a world the run's scene holds each raster-less layer at <= 4 M posts
// (the detail layer of data/terrain/world_nominal.yaml at ~75 m): the frames
// bring their own rings.
constexpr int64_t kWorldSceneMaxPostsPerLayer = 4'000'000;
// Beams march the world with heights at posts lod * (height above terrain)
// apart (the detail left out is a few per cent of the height still to go),
// and meet it on posts 1 mrad of range apart: the footprint of a laser
// altimeter's beam (radar beams are wider still).
constexpr double kWorldBeamLodFraction = 0.02;
constexpr double kWorldBeamFootprintRad = 1e-3;

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// JSON numbers: non-finite values become null.
nlohmann::json Num(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}
nlohmann::json Vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({Num(v.x()), Num(v.y()), Num(v.z())});
}

nlohmann::json EventJson(const EventRecord& e) {
  return {{"name", e.name},
          {"time_s", Num(e.t_s)},
          {"altitude_m", Num(e.altitude_m)},
          {"height_m", Num(e.height_m)},
          {"speed_mps", Num(e.speed_mps)},
          {"mass_kg", Num(e.mass_kg)},
          {"delta_v_mps", Num(e.dv_mps)},
          {"position_L_m", Vec(e.p_L)},
          {"velocity_L_mps", Vec(e.v_L)}};
}

nlohmann::json PlanJson(const FlightPlan& p) {
  return {{"deorbit_time_s", Num(p.deorbit_time_s)},
          {"deorbit_delta_v_mps", Num(p.deorbit_delta_v_mps)},
          {"braking_duration_s", Num(p.braking_duration_s)}};
}

// Streams trajectory rows.
class TrajectoryWriter {
 public:
  TrajectoryWriter(const std::filesystem::path& path, const LandingFrame& L,
                   const TerrainSource& terrain)
      : file_(path), L_(L), terrain_(terrain) {
    file_.stream()
        << "t_s,phase,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,east_m,north_m,up_m,lat_deg,lon_deg,"
           "altitude_m,height_m,speed_mps,mass_kg,thrust_n,throttle\n";
  }
  void Append(const FlightSample& s) {
    const Eigen::Vector3d p = s.y.head<3>();
    const Eigen::Vector3d v = s.y.segment<3>(3);
    const Eigen::Vector3d pl = L_.ToL(p);
    const Geodetic g = Ellipsoid::Moon().CalcGeodetic(p);
    const double h = terrain_.CalcHeightAboveTerrain(p);
    file_.stream() << fmt::format(
        "{:.6f},{},{:.4f},{:.4f},{:.4f},{:.6f},{:.6f},{:.6f},{:.4f},{:.4f},{:.4f},{:.9f},{:.9f},{:."
        "4f},{:.4f},"
        "{:.6f},{:.4f},{:.3f},{:.6f}\n",
        s.t_s, FlightPhaseToString(s.phase), p.x(), p.y(), p.z(), v.x(), v.y(), v.z(), pl.x(),
        pl.y(), pl.z(), g.lat_rad * kRadToDeg, g.lon_rad * kRadToDeg, g.alt_m, h, v.norm(), s.y[6],
        s.thrust_n, s.throttle);
    ++rows_;
  }
  void Commit() { file_.Commit(); }
  long rows() const { return rows_; }

 private:
  AtomicOutputFile file_;
  const LandingFrame& L_;
  const TerrainSource& terrain_;
  long rows_ = 0;
};

// Streams nav/estimate.csv: the flight software's estimate at every step,
// its three-sigma bounds and validity, and (the recorder's addition) the
// estimate minus truth at the same time.
class EstimateWriter {
 public:
  explicit EstimateWriter(const std::filesystem::path& path) : file_(path) {
    file_.stream() << "t_s,phase,px_m,py_m,pz_m,vx_mps,vy_mps,vz_mps,px_3sigma_m,py_3sigma_m,"
                      "pz_3sigma_m,vx_3sigma_mps,vy_3sigma_mps,vz_3sigma_mps,valid,"
                      "err_px_m,err_py_m,err_pz_m,err_vx_mps,err_vy_mps,err_vz_mps\n";
  }
  void Append(const NavEstimate& e, const SimState& truth, FlightPhase phase) {
    const Eigen::Matrix<double, 6, 1> s3 = e.CalcThreeSigma();
    const Eigen::Vector3d dp = e.p_MB_M - truth.head<3>();
    const Eigen::Vector3d dv = e.v_MB_M - truth.segment<3>(3);
    std::string row = fmt::format("{:.6f},{}", e.t_s, FlightPhaseToString(phase));
    for (int k = 0; k < 3; ++k) row += "," + FormatDouble(e.p_MB_M[k]);
    for (int k = 0; k < 3; ++k) row += "," + FormatDouble(e.v_MB_M[k]);
    for (int k = 0; k < 6; ++k) row += "," + FormatDouble(s3[k]);
    row += e.valid ? ",1" : ",0";
    for (int k = 0; k < 3; ++k) row += "," + FormatDouble(dp[k]);
    for (int k = 0; k < 3; ++k) row += "," + FormatDouble(dv[k]);
    file_.stream() << row << "\n";
  }
  void Commit() { file_.Commit(); }

 private:
  AtomicOutputFile file_;
};

// nav/updates.csv: every measurement update of the navigation filter.
void WriteUpdates(const std::filesystem::path& path, const std::vector<NavUpdateRecord>& updates) {
  AtomicOutputFile file(path);
  file.stream() << "t_s,type,sensor,dim,innovation_1,innovation_2,innovation_3,nis,accepted,"
                   "reason\n";
  for (const NavUpdateRecord& u : updates) {
    std::string row = fmt::format("{:.6f},{},{},{}", u.t_s, u.type, u.sensor, u.dim);
    for (int k = 0; k < 3; ++k) row += "," + (k < u.dim ? FormatDouble(u.innovation[k]) : "");
    row += "," + (u.dim > 0 ? FormatDouble(u.nis) : "");
    row += u.accepted ? ",1," : ",0,";
    std::string reason = u.reason;
    for (char& c : reason) {
      if (c == ',') c = ';';
    }
    file.stream() << row << reason << "\n";
  }
  file.Commit();
}

// Running statistics of the estimate against truth (the recorder's side).
struct NavScore {
  double nees_sum = 0.0;
  long nees_count = 0;
  NavEstimate last;
  SimState last_truth = SimState::Zero();
  bool have_last = false;
  void Add(const NavEstimate& e, const SimState& truth) {
    last = e;
    last_truth = truth;
    have_last = true;
    if (!e.valid) return;
    Eigen::Matrix<double, 6, 1> err;
    err << e.p_MB_M - truth.head<3>(), e.v_MB_M - truth.segment<3>(3);
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(e.covariance);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return;
    const double nees = err.dot(ldlt.solve(err));
    if (!std::isfinite(nees)) return;
    nees_sum += nees;
    ++nees_count;
  }
};

// summary.json's nav block of one estimator: its estimate error at the end
// of the flight, mean NEES, update counts and NIS per type, and the
// smoother's solve statistics.
nlohmann::json NavFilterJson(const NavFilter& filter, NavEstimator estimator, const NavScore& score,
                             bool touchdown) {
  nlohmann::json nav;
  nav["estimator"] = NavEstimatorToString(estimator);
  // The estimate error of the flight software's last estimate (at or just
  // before touchdown), estimate minus truth at the estimate's time.
  double dp = std::numeric_limits<double>::quiet_NaN(), dv = dp;
  if (score.have_last) {
    dp = (score.last.p_MB_M - score.last_truth.head<3>()).norm();
    dv = (score.last.v_MB_M - score.last_truth.segment<3>(3)).norm();
  }
  nav[touchdown ? "touchdown_position_error_m" : "final_position_error_m"] = Num(dp);
  nav[touchdown ? "touchdown_velocity_error_mps" : "final_velocity_error_mps"] = Num(dv);
  nav["nees_mean"] = score.nees_count > 0
                         ? Num(score.nees_sum / static_cast<double>(score.nees_count))
                         : nlohmann::json(nullptr);
  nav["nees_dim"] = 6;
  nlohmann::json ups = nlohmann::json::object();
  for (const auto& [type, c] : filter.CountUpdates()) {
    ups[type] = {{"accepted", c.accepted}, {"rejected", c.rejected}, {"invalid", c.invalid}};
  }
  nav["updates"] = ups;
  nlohmann::json nis = nlohmann::json::object();
  for (const auto& [type, n] : SummarizeNis(filter.updates())) {
    nis[type] = {{"count", n.count},
                 {"dof_per_update", Num(n.dof_per_update)},
                 {"mean", Num(n.mean)},
                 {"band_95", {Num(n.band_lo), Num(n.band_hi)}},
                 {"in_band", n.in_band()}};
  }
  nav["nis"] = nis;
  const NavFilter* inner = &filter;
  if (const auto* w = dynamic_cast<const TrnResetFilter*>(inner)) inner = &w->inner();
  if (const auto* sm = dynamic_cast<const Smoother*>(inner)) {
    const SmootherStats& st = sm->stats();
    nav["smoother"] = {
        {"keyframes", st.keyframes},
        {"solves", st.solves},
        {"marginalized", st.marginalized},
        {"iterations_per_solve", st.solves > 0 ? Num(static_cast<double>(st.iterations) / st.solves)
                                               : nlohmann::json(nullptr)},
        {"solve_ms_mean",
         st.solves > 0 ? Num(1e3 * st.solve_seconds / st.solves) : nlohmann::json(nullptr)},
        {"solve_ms_max", Num(1e3 * st.max_solve_seconds)}};
    spdlog::info("smoother: {} keyframes, {} solves ({:.2f} ms mean, {:.2f} ms max)", st.keyframes,
                 st.solves, st.solves > 0 ? 1e3 * st.solve_seconds / st.solves : 0.0,
                 1e3 * st.max_solve_seconds);
  }
  return nav;
}

std::unique_ptr<TerrainSource> MakeOnboardMap(const ScenarioConfig& sc, const TerrainSource& truth,
                                              const RngStreams& streams) {
  if (!sc.onboard_map.dem.empty()) return LoadDem(sc.onboard_map.dem);
  const double spacing =
      sc.onboard_map.spacing_m > 0 ? sc.onboard_map.spacing_m : 2.0 * truth.resolution_m();
  Rng rng = streams.Stream("onboard_map");
  const double bias = sc.onboard_map.bias_sigma_m * rng.Normal();
  return std::make_unique<ResampledTerrain>(truth, sc.site_lat_rad, sc.site_lon_rad, spacing, bias,
                                            sc.onboard_map.noise_sigma_m, rng.NextU64());
}

nlohmann::json TargetingJson(const TargetingResult& t) {
  nlohmann::json j;
  j["converged"] = t.success;
  j["message"] = t.message;
  j["iterations"] = static_cast<int>(t.iterations.empty() ? 0 : t.iterations.size() - 1);
  j["flights"] = t.flights;
  j["plan"] = PlanJson(t.plan);
  j["gate_position_error_m"] = Num(t.gate_run.gate_position_error_L.norm());
  j["gate_velocity_error_mps"] = Num(t.gate_run.gate_velocity_error_L.norm());
  j["periapsis_altitude_m"] = Num(t.gate_run.periapsis_altitude_m);
  nlohmann::json its = nlohmann::json::array();
  for (const auto& it : t.iterations) {
    nlohmann::json r = nlohmann::json::array();
    for (double x : it.residuals) r.push_back(Num(x));
    its.push_back({{"iteration", it.iteration},
                   {"plan", PlanJson(it.plan)},
                   {"residuals", r},
                   {"norm", Num(it.norm)}});
  }
  j["history"] = its;
  if (t.optimized) {
    j["optimizer"] = {{"nominal_plan", PlanJson(t.nominal_plan)},
                      {"nominal_propellant_to_gate_kg", Num(t.nominal_propellant_to_gate_kg)},
                      {"optimized_propellant_to_gate_kg", Num(t.propellant_to_gate_kg)},
                      {"saving_kg", Num(t.nominal_propellant_to_gate_kg - t.propellant_to_gate_kg)},
                      {"ignition_throttle", Num(t.optimized_ignition_throttle)},
                      {"peak_throttle", Num(t.optimized_peak_throttle)}};
  }
  return j;
}

}  // namespace

RunSummary RunScenario(const ScenarioConfig& sc, const std::filesystem::path& out_dir,
                       const RunOptions& options) {
  const auto t_start = Clock::now();
  {
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec || !std::filesystem::is_directory(out_dir)) {
      throw DataError(out_dir, "cannot create the output folder: " +
                                   (ec ? ec.message() : std::string("a file of that name exists")));
    }
    // summary.json marks a complete folder: a rerun removes it first and
    // writes it last, so a rerun killed half-way never looks complete.
    std::filesystem::remove(out_dir / "summary.json", ec);
  }
  const std::filesystem::path log_partial = out_dir / "run.log.partial";
  SetLogFile(log_partial);
  struct LogCloser {
    std::filesystem::path partial, final_path;
    ~LogCloser() {
      CloseLogFile();
      std::error_code ec;
      std::filesystem::rename(partial, final_path, ec);
    }
  } closer{log_partial, out_dir / "run.log"};

  spdlog::info("scenario {} ({}), vehicle {}, site ({:.4f}, {:.4f}) deg", sc.name, sc.source,
               sc.vehicle.name, sc.site_lat_rad * kRadToDeg, sc.site_lon_rad * kRadToDeg);
  WriteFileAtomically(out_dir / "config.resolved.yaml", FormatResolvedScenario(sc));

  // --- world ---
  const std::unique_ptr<GravityModel> gravity =
      MakeGravityModel(sc.gravity.spec, sc.gravity.degree);
  std::unique_ptr<GravityModel> targeting_gravity;
  if (gravity->degree() > sc.gravity.targeting_degree) {
    targeting_gravity = MakeGravityModel(sc.gravity.spec, sc.gravity.targeting_degree);
  }
  spdlog::info("gravity: {}{}", gravity->description(),
               targeting_gravity ? " (targeter: " + targeting_gravity->description() + ")" : "");
  const auto t_terrain = Clock::now();
  const std::unique_ptr<TerrainStack> terrain = MakeTerrainStack(sc.terrain);
  spdlog::info("terrain: {} ({:.2f} s)", terrain->description(), Seconds(t_terrain, Clock::now()));
  if (!terrain->Covers(sc.site_lat_rad, sc.site_lon_rad) ||
      !std::isfinite(terrain->CalcHeight(sc.site_lat_rad, sc.site_lon_rad))) {
    throw ConfigError(sc.source, 0, "site", "the site lies outside the terrain's coverage");
  }
  const LandingFrame L(sc.site_lat_rad, sc.site_lon_rad);
  if (sc.divert) {
    // A divert site off the terrain is a site no sensor or map can reach.
    const Eigen::Vector2d& en = sc.divert->site_en_L;
    const Geodetic g = L.GeodeticOfL(Eigen::Vector3d(en.x(), en.y(), 0.0));
    if (!terrain->Covers(g.lat_rad, g.lon_rad) ||
        !std::isfinite(terrain->CalcHeight(g.lat_rad, g.lon_rad))) {
      throw ConfigError(sc.source, 0, "divert.site_en_m",
                        fmt::format("the divert site ({:.0f} E, {:.0f} N) m, at ({:.6f}, {:.6f}) "
                                    "deg, lies outside the terrain's coverage",
                                    en.x(), en.y(), g.lat_rad * kRadToDeg, g.lon_rad * kRadToDeg));
    }
  }
  const double site_h = terrain->CalcHeight(sc.site_lat_rad, sc.site_lon_rad);
  spdlog::info("site terrain height {:.2f} m", site_h);
  const RngStreams streams(sc.seed, sc.run_index);
  // The flight software's map: never the truth terrain itself.
  const std::unique_ptr<TerrainSource> onboard_map = MakeOnboardMap(sc, *terrain, streams);
  const double map_site_h = onboard_map->CalcHeight(sc.site_lat_rad, sc.site_lon_rad);
  if (!std::isfinite(map_site_h)) {
    throw ConfigError(sc.source, 0, "onboard_map", "the onboard map does not cover the site");
  }
  spdlog::info("{}; site height on the map {:.2f} m", onboard_map->description(), map_site_h);
  // The sensors cast on the Embree scene of the terrain stack, built
  // once per run (native posts of every layer; render/embree_scene.h); the
  // ray-march (render/ray_march.h) stays as the cross-check in the tests.
  // Over a world with procedural detail (env/world_detail.h) that scene holds
  // the detail at coarse posts only: the imaging sensors cast on rings of
  // posts at half their GSD under each frame, inside it (sim/frame_terrain.h),
  // and the beams (altimeters, velocimeters) march the full surface, its
  // levels of detail following the height above it.
  const bool world_detail = terrain->has_levels_of_detail();

  // --- sensors (built before the scene and the targeting: a bad sensor fails at once) ---
  std::vector<std::unique_ptr<ScheduledModel>> models;
  if (sc.sensors) {
    ModelBuildContext ctx;
    ctx.streams = &streams;
    ctx.out_dir = out_dir;
    models = MakeDefaultModelRegistry().MakeModels(*sc.sensors, ctx);
  }
  std::vector<ScheduledModel*> model_ptrs;
  bool draws_frames = false;
  for (auto& m : models) {
    model_ptrs.push_back(m.get());
    draws_frames = draws_frames || m->draws_frames();
  }

  // Over a world, a run whose sensors are all beams needs no Embree scene.
  std::optional<EmbreeScene> scene;
  std::vector<LocalLayerSpec> world_local;
  if (world_detail && draws_frames) {
    // Around the site, 2000 posts over up to 30 km (short of a pole): the
    // near field the frames' outer rings hand their rays to (long shadows at
    // low sun) stays close to the fine surface.
    const double half =
        std::min(15000.0, 0.95 * (0.5 * kPi - std::abs(sc.site_lat_rad)) * Ellipsoid::Moon().a());
    world_local.push_back({half, 2.0 * half / 1998.0});
  }
  if (!world_detail || draws_frames) {
    scene.emplace(*terrain,
                  PlanSceneLayers(*terrain, L, world_local, 0.25,
                                  world_detail ? kWorldSceneMaxPostsPerLayer : 16'000'000));
  }
  std::optional<TerrainRayMarcher> beam_caster;
  if (world_detail) {
    RayMarchConfig rc;
    rc.lod_fraction = kWorldBeamLodFraction;
    rc.footprint_rad = kWorldBeamFootprintRad;
    beam_caster.emplace(*terrain, rc);
    spdlog::info(
        "terrain detail: frames on rings at half their GSD, beams on posts 1 mrad of range apart");
  }

  FlightWorld world;
  world.gravity = gravity.get();
  world.terrain = terrain.get();
  world.onboard_map = onboard_map.get();
  world.ray_caster = beam_caster ? static_cast<const RayCaster*>(&*beam_caster) : &*scene;
  world.frame_scene = world_detail && scene ? &*scene : nullptr;
  world.landing_frame = &L;
  world.site_height_m = map_site_h;
  world.vehicle = &sc.vehicle;

  RunSummary summary;
  nlohmann::json js;
  js["scenario"] = sc.name;
  js["vehicle"] = sc.vehicle.name;
  js["gravity"] = gravity->description();
  js["terrain"] = terrain->description();
  js["site"] = {{"lat_deg", sc.site_lat_rad * kRadToDeg},
                {"lon_deg", sc.site_lon_rad * kRadToDeg},
                {"terrain_height_m", site_h}};

  // --- targeting ---
  const auto t_target = Clock::now();
  {
    FlightWorld tw = world;
    if (targeting_gravity) tw.gravity = tw.guidance_gravity = targeting_gravity.get();
    FlightOptions topt = sc.flight;
    topt.stop_after = FlightPhase::kBraking;
    topt.measure_periapsis = true;
    topt.limit_propellant = false;
    FlightSimulator tsim(tw, sc.orbit, sc.guidance, topt);
    FlightPlan guess =
        CalcInitialGuess(tsim, sc.targeting, sc.vehicle, sc.flight.pdi_altitude_m, gravity->gm(),
                         sc.orbit.initial_phase_rad, sc.guidance.approach.gate_range_m);
    guess.deorbit_delta_v_mps =
        sc.targeting.solve_delta_v ? guess.deorbit_delta_v_mps : sc.deorbit_delta_v_mps;
    if (!sc.targeting.solve_delta_v) guess.deorbit_delta_v_mps = sc.deorbit_delta_v_mps;
    spdlog::info("targeting: first guess deorbit t={:.1f} s dV={:.3f} m/s braking {:.1f} s",
                 guess.deorbit_time_s, guess.deorbit_delta_v_mps, guess.braking_duration_s);
    summary.targeting = SolveFlightPlan(tsim, sc.targeting, guess,
                                        [](const std::string& s) { spdlog::info("{}", s); });
    if (summary.targeting.success && targeting_gravity) {
      // Polish on the full field (warm start: a few iterations).
      FlightWorld fw = world;
      FlightSimulator fsim(fw, sc.orbit, sc.guidance, topt);
      TargetingConfig tc = sc.targeting;
      tc.optimize_propellant = false;
      const TargetingResult polished =
          SolveFlightPlan(fsim, tc, summary.targeting.plan,
                          [](const std::string& s) { spdlog::info("{} [full field]", s); });
      TargetingResult merged = summary.targeting;
      merged.success = polished.success;
      merged.message = polished.message + " (after the full-field polish)";
      merged.plan = polished.plan;
      merged.gate_run = polished.gate_run;
      merged.flights += polished.flights;
      for (auto it : polished.iterations) {
        it.note = "full field";
        merged.iterations.push_back(it);
      }
      summary.targeting = merged;
    }
  }
  summary.targeting_wall_time_s = Seconds(t_target, Clock::now());
  spdlog::info("targeting: {} ({:.2f} s wall)", summary.targeting.message,
               summary.targeting_wall_time_s);
  js["targeting"] = TargetingJson(summary.targeting);
  if (!summary.targeting.success) {
    js["outcome"] = OutcomeToString(Outcome::kTargetingFailed);
    js["reason"] = summary.targeting.message;
    WriteFileAtomically(out_dir / "summary.json", js.dump(2) + "\n");
    summary.flight.outcome = Outcome::kTargetingFailed;
    throw ConfigError(sc.source, 0, "targeting",
                      "the gates cannot be met: " + summary.targeting.message);
  }

  // --- the flight ---
  const auto t_flight = Clock::now();
  FlightOptions fo = sc.flight;
  fo.measure_periapsis = true;
  FlightSimulator sim(world, sc.orbit, sc.guidance, fo);
  sim.set_models(model_ptrs);
  TrajectoryWriter traj(out_dir / "trajectory.csv", L, *terrain);
  sim.set_recorder([&](const FlightSample& s) { traj.Append(s); });
  EstimateWriter estimates(out_dir / "nav" / "estimate.csv");
  NavScore nav_score;
  // The navigation filter: its onboard gravity model, and the initial
  // knowledge drawn from the run's streams at the start of the orbit and,
  // as a state-vector update from the ground, of the descent coast. A
  // baseline estimator (nav.baseline) gets the same measurements, the same
  // initial knowledge and the same estimate requests (sim/nav_tee.h).
  std::unique_ptr<GravityModel> nav_gravity;
  std::unique_ptr<NavFilter> filter;
  std::unique_ptr<NavFilter> baseline;
  std::unique_ptr<NavTee> tee;
  std::optional<EstimateWriter> baseline_estimates;
  NavScore baseline_score;
  Rng knowledge_rng = streams.Stream("nav_initial_knowledge");
  sim.set_estimate_recorder([&](const NavEstimate& e, const SimState& truth, FlightPhase phase) {
    estimates.Append(e, truth, phase);
    nav_score.Add(e, truth);
    if (tee) {
      baseline_estimates->Append(tee->last_baseline_estimate(), truth, phase);
      baseline_score.Add(tee->last_baseline_estimate(), truth);
    }
  });
  if (sc.nav_mode == NavMode::kFilter) {
    nav_gravity = MakeGravityModel(sc.gravity.spec,
                                   std::min(sc.nav_filter.gravity_degree, gravity->degree()));
    filter = MakeNavFilter(sc.nav_filter, *nav_gravity, *onboard_map);
    spdlog::info("navigation: {} on {}", NavEstimatorToString(sc.nav_filter.estimator),
                 nav_gravity->description());
    if (sc.nav_filter.baseline) {
      NavFilterConfig bc = sc.nav_filter;
      bc.estimator = *sc.nav_filter.baseline;
      baseline = MakeNavFilter(bc, *nav_gravity, *onboard_map);
      tee = std::make_unique<NavTee>(*filter, *baseline);
      baseline_estimates.emplace(out_dir / "nav" / "baseline_estimate.csv");
      spdlog::info("navigation baseline: {} on the same measurements (nav/baseline_*.csv)",
                   NavEstimatorToString(bc.estimator));
      sim.set_nav_source(tee.get());
    } else {
      sim.set_nav_source(filter.get());
    }
    sim.set_phase_listener([&](FlightPhase phase, double t, const SimState& y) {
      if (phase != FlightPhase::kOrbit && phase != FlightPhase::kDescentCoast) return;
      const Eigen::Vector3d p = y.head<3>();
      const Eigen::Vector3d v = y.segment<3>(3);
      const Eigen::Matrix<double, 6, 6> P =
          CalcInitialKnowledgeCovariance(sc.nav_filter.initial_knowledge, p, v);
      const Eigen::Matrix<double, 6, 6> C = P.llt().matrixL();
      Eigen::Matrix<double, 6, 1> n;
      for (int k = 0; k < 6; ++k) n[k] = knowledge_rng.Normal();
      const Eigen::Matrix<double, 6, 1> e = C * n;
      filter->Initialize(t, p + e.head<3>(), v + e.tail<3>(), P);
      if (baseline) baseline->Initialize(t, p + e.head<3>(), v + e.tail<3>(), P);
    });
  }
  if (sc.divert) sim.set_divert(*sc.divert);
  if (!sc.faults.empty()) sim.set_faults(sc.faults);
  std::unique_ptr<HdaFlightModel> hda;
  if (sc.hda) {
    hda = std::make_unique<HdaFlightModel>(LoadHdaLoopConfig(*sc.hda, sc.vehicle.hda), out_dir);
    sim.set_flight_software_hook([&](FlightSoftware& fsw) { hda->Attach(fsw); });
  }
  auto last_progress = Clock::now();
  if (options.progress_period_s > 0) {
    sim.set_progress([&](double t, FlightPhase phase) {
      const auto now = Clock::now();
      if (Seconds(last_progress, now) >= options.progress_period_s) {
        last_progress = now;
        spdlog::info("flying: t = {:.0f} s, phase {}", t, FlightPhaseToString(phase));
      }
    });
  }
  summary.flight = sim.Fly(summary.targeting.plan);
  summary.flight_wall_time_s = Seconds(t_flight, Clock::now());
  const FlightResult& fr = summary.flight;
  traj.Commit();
  estimates.Commit();
  if (filter) WriteUpdates(out_dir / "nav" / "updates.csv", filter->updates());
  if (baseline) {
    baseline_estimates->Commit();
    WriteUpdates(out_dir / "nav" / "baseline_updates.csv", baseline->updates());
  }
  for (auto& m : models) m->Finish();
  WriteTerrainMap(*terrain, L, sc.output.terrain_map_half_width_m, sc.output.terrain_map_points,
                  out_dir / "terrain_map.csv");

  // --- summaries ---
  nlohmann::json events = nlohmann::json::array();
  for (const auto& e : fr.events) events.push_back(EventJson(e));
  WriteFileAtomically(out_dir / "events.json", events.dump(2) + "\n");

  js["outcome"] = OutcomeToString(fr.outcome);
  js["reason"] = fr.reason;
  js["events"] = events;
  const EventRecord* td = fr.FindEvent("touchdown");
  if (td) {
    const Eigen::Vector3d v_L = td->v_L;
    js["touchdown"] = {{"time_s", Num(td->t_s)},
                       {"position_error_m", Num(td->p_L.head<2>().norm())},
                       {"position_L_m", Vec(td->p_L)},
                       {"vertical_speed_mps", Num(std::abs(v_L.z()))},
                       {"horizontal_speed_mps", Num(v_L.head<2>().norm())}};
  } else {
    js["touchdown"] = nullptr;
  }
  const double m_end = fr.final_state.y[6];
  js["landed_mass_kg"] = td ? Num(m_end) : nlohmann::json(nullptr);
  js["final_mass_kg"] = Num(m_end);
  js["propellant_used_kg"] = Num(sc.vehicle.mass_kg - m_end);
  js["propellant_remaining_kg"] = Num(m_end - sc.vehicle.dry_mass_kg());
  nlohmann::json phases = nlohmann::json::object();
  double dv_total = 0.0;
  for (const auto& p : fr.phases) {
    phases[FlightPhaseToString(p.phase)] = {{"start_s", Num(p.start_s)},
                                            {"end_s", Num(p.end_s)},
                                            {"delta_v_mps", Num(p.delta_v_mps)},
                                            {"propellant_kg", Num(p.propellant_kg)},
                                            {"max_throttle_demand", Num(p.max_throttle_demand)}};
    dv_total += p.delta_v_mps;
  }
  js["phases"] = phases;
  js["delta_v_total_mps"] = Num(dv_total);
  {
    // Two-body prediction from the post-burn state (inertial elements).
    const Eigen::Vector3d p = fr.post_deorbit.y.head<3>();
    const Eigen::Vector3d v_I = fr.post_deorbit.y.segment<3>(3) + MoonAngularVelocity().cross(p);
    const double mu = gravity->gm();
    const double energy = 0.5 * v_I.squaredNorm() - mu / p.norm();
    const double a = -mu / (2.0 * energy);
    const double e = (((v_I.squaredNorm() - mu / p.norm()) * p - p.dot(v_I) * v_I) / mu).norm();
    js["periapsis"] = {
        {"altitude_m", Num(fr.periapsis_altitude_m)},
        {"time_s", Num(fr.periapsis_time_s)},
        {"kepler_radius_m", Num(a * (1.0 - e))},
        {"kepler_altitude_above_equatorial_radius_m", Num(a * (1.0 - e) - Ellipsoid::Moon().a())}};
  }
  js["gate_errors"] = {{"approach_position_m", Num(fr.gate_position_error_L.norm())},
                       {"approach_velocity_mps", Num(fr.gate_velocity_error_L.norm())},
                       {"vertical_descent_position_m", Num(fr.vd_position_error_L.norm())},
                       {"vertical_descent_velocity_mps", Num(fr.vd_velocity_error_L.norm())}};
  if (sc.reference) {  // the scenario's own reference values (none: no comparison)
    nlohmann::json ref = nlohmann::json::object();
    if (sc.reference->landed_mass_kg) ref["landed_mass_kg"] = *sc.reference->landed_mass_kg;
    if (sc.reference->descent_propellant_kg) {
      ref["descent_propellant_kg"] = *sc.reference->descent_propellant_kg;
    }
    if (td && sc.reference->landed_mass_kg) {
      const double m_ref = *sc.reference->landed_mass_kg;
      ref["landed_mass_error_percent"] = Num(100.0 * (m_end - m_ref) / m_ref);
    }
    js["reference"] = ref;
  }
  // Flight-software facts that a perfect-navigation run without a divert
  // does not have (so that such runs keep their summary unchanged).
  if (!fr.diverts.empty()) {
    nlohmann::json d = nlohmann::json::array();
    for (const RetargetResult& r : fr.diverts) {
      d.push_back({{"accepted", r.accepted},
                   {"reason", r.reason},
                   {"site_en_m", {Num(r.site_en_L.x()), Num(r.site_en_L.y())}},
                   {"site_height_m", Num(r.site_height_m)},
                   {"delta_v_required_mps", Num(r.delta_v_required_mps)},
                   {"delta_v_available_mps", Num(r.delta_v_available_mps)},
                   {"propellant_required_kg", Num(r.propellant_required_kg)},
                   {"propellant_available_kg", Num(r.propellant_available_kg)},
                   {"peak_throttle_demand", Num(r.peak_throttle_demand)}});
    }
    js["diverts"] = d;
    if (td) {
      const Eigen::Vector2d site =
          fr.diverts.back().accepted ? fr.diverts.back().site_en_L : Eigen::Vector2d::Zero();
      js["touchdown"]["divert_site_error_m"] = Num((td->p_L.head<2>() - site).norm());
    }
  }
  if (hda) {
    // Scored here, on the truth side: the world's terrain at the map's cells.
    nlohmann::json h;
    h["frames_used"] = hda->frames_received();
    if (hda->result()) {
      const HdaResult& r = *hda->result();
      const HdaTruthScore score =
          ScoreAgainstTruth(r, SampleElevationGrid(*terrain, L, r.elevation), hda->config().map);
      WriteHdaProducts(out_dir / hda->config().output_dir, r, L, hda->config().map, &score);
      h["status"] = HdaStatusToString(r.status);
      h["reason"] = r.reason;
      h["time_s"] = Num(hda->map_time_s());
      h["false_negative_rate"] = Num(score.false_negative_rate);
      h["false_positive_rate"] = Num(score.false_positive_rate);
      h["cells"] = {{"true_positive", score.true_positive},
                    {"false_negative", score.false_negative},
                    {"false_positive", score.false_positive},
                    {"true_negative", score.true_negative},
                    {"no_data", score.no_data}};
      if (r.ok()) {
        h["selected_site_L_m"] = {Num(r.site_en_m.x()), Num(r.site_en_m.y())};
        h["divert_m"] = Num(r.site_en_m.norm());
        h["site_truly_safe"] = score.site_truly_safe;
        h["site_slope_deg"] = Num(r.site.slope_rad * kRadToDeg);
        h["site_roughness_m"] = Num(r.site.roughness_m);
        if (td) {
          js["touchdown"]["distance_to_selected_site_m"] =
              Num((td->p_L.head<2>() - r.site_en_m).norm());
        }
      } else {
        h["selected_site_L_m"] = nullptr;
        h["divert_m"] = Num(0.0);
        h["site_truly_safe"] = false;
      }
    } else {
      h["status"] = HdaStatusToString(HdaStatus::kFailed);
      h["reason"] = !hda->error().empty()
                        ? hda->error()
                        : fmt::format("{} of {} frames received", hda->frames_received(),
                                      hda->config().frames);
      h["selected_site_L_m"] = nullptr;
      h["site_truly_safe"] = false;
    }
    js["hda"] = h;
  }
  if (std::isfinite(fr.engine_cutoff_time_s)) {
    js["engine_cutoff_time_s"] = Num(fr.engine_cutoff_time_s);
  }
  nlohmann::json sensors = nlohmann::json::object();
  for (const auto& m : models) sensors[m->name()] = {{"samples", m->samples()}};
  js["sensors"] = sensors;
  if (filter) {
    nlohmann::json nav = NavFilterJson(*filter, sc.nav_filter.estimator, nav_score, td != nullptr);
    nav["mode"] = NavModeToString(sc.nav_mode);
    if (baseline) {
      nav["baseline"] =
          NavFilterJson(*baseline, *sc.nav_filter.baseline, baseline_score, td != nullptr);
    }
    js["nav"] = nav;
  }
  WriteFileAtomically(out_dir / "summary.json", js.dump(2) + "\n");

  summary.wall_time_s = Seconds(t_start, Clock::now());
  const double t_end = fr.final_state.t_s;
  spdlog::info("outcome {}: {} | t = {:.1f} s, mass {:.1f} kg, {} integrator steps",
               OutcomeToString(fr.outcome), fr.reason, t_end, m_end, fr.steps);
  if (td) {
    spdlog::info("touchdown: position error {:.3f} m, vertical {:.3f} m/s, horizontal {:.3f} m/s",
                 td->p_L.head<2>().norm(), std::abs(td->v_L.z()), td->v_L.head<2>().norm());
  }
  spdlog::info("wall time {:.2f} s (targeting {:.2f} s, flight {:.2f} s: {:.0f}x real time)",
               summary.wall_time_s, summary.targeting_wall_time_s, summary.flight_wall_time_s,
               t_end / std::max(summary.flight_wall_time_s, 1e-9));
  return summary;
}

}  // namespace trnsim

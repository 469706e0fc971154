// Descent benchmark: the nominal LSAM flight from the 100 km orbit to
// touchdown with 165x165 gravity (LP165P when ../shared/data/moon has it, else
// the builtin field), LDEM_4 (else the embedded procedural terrain) and the
// altimeter and velocimeter at 5 Hz; no imagery. The plan is targeted once in
// the setup (on the 8x8 truncation); the timed loop is the flight itself.
// Reports the flight's wall time and real-time factor (simulated / wall).

#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "env/gravity.h"
#include "render/ray_march.h"
#include "sim/flight.h"
#include "sim/scenario.h"
#include "sim/scheduler.h"
#include "sim/targeter.h"

namespace trnsim {
namespace {

ScenarioConfig BenchScenario() {
  const std::filesystem::path lola =
      std::filesystem::path(TRNSIM_SOURCE_DIR) / "data/scenarios/nominal_lsam_lola.yaml";
  const std::filesystem::path data = std::filesystem::path(TRNSIM_SHARED_DATA_DIR) / "moon";
  if (std::filesystem::exists(data / "LP165P.cof") &&
      std::filesystem::exists(data / "LDEM_4.LBL")) {
    return LoadScenarioFile(lola);
  }
  return LoadEmbeddedNominalScenario();
}

void BM_NominalLsamDescent(benchmark::State& state) {
  const ScenarioConfig sc = BenchScenario();
  const auto gravity = MakeGravityModel(sc.gravity.spec, sc.gravity.degree);
  const auto tgravity = MakeGravityModel(sc.gravity.spec, std::min(8, gravity->degree()));
  const auto terrain = MakeTerrainStack(sc.terrain);
  const LandingFrame L(sc.site_lat_rad, sc.site_lon_rad);
  const TerrainRayMarcher caster(*terrain);
  FlightWorld world;
  world.gravity = gravity.get();
  world.terrain = terrain.get();
  world.ray_caster = &caster;
  world.landing_frame = &L;
  world.site_height_m = terrain->CalcHeight(sc.site_lat_rad, sc.site_lon_rad);
  world.vehicle = &sc.vehicle;
  FlightWorld tw = world;
  tw.gravity = tw.guidance_gravity = tgravity.get();
  FlightOptions topt = sc.flight;
  topt.stop_after = FlightPhase::kBraking;
  topt.measure_periapsis = true;
  topt.limit_propellant = false;
  FlightSimulator tsim(tw, sc.orbit, sc.guidance, topt);
  const FlightPlan guess =
      CalcInitialGuess(tsim, sc.targeting, sc.vehicle, sc.flight.pdi_altitude_m, gravity->gm(),
                       sc.orbit.initial_phase_rad, sc.guidance.approach.gate_range_m);
  const TargetingResult plan =
      SolveFlightPlan(tsim, sc.targeting, guess, [](const std::string&) {});
  if (!plan.success) {
    state.SkipWithError(plan.message.c_str());
    return;
  }
  double sim_s = 0.0, wall_s = 0.0;
  long steps = 0;
  bool landed = true;
  for (auto _ : state) {
    const RngStreams streams(sc.seed, 0);
    ModelBuildContext ctx;
    ctx.streams = &streams;
    auto models = MakeDefaultModelRegistry().MakeModels(*sc.sensors, ctx);
    std::vector<ScheduledModel*> ptrs;
    for (auto& m : models) ptrs.push_back(m.get());
    FlightSimulator sim(world, sc.orbit, sc.guidance, sc.flight);
    sim.set_models(ptrs);
    const auto t0 = std::chrono::steady_clock::now();
    const FlightResult r = sim.Fly(plan.plan);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim_s += r.final_state.t_s;
    steps = r.steps;
    landed = landed && r.outcome == Outcome::kLanded;
    benchmark::DoNotOptimize(r.final_state.y);
  }
  state.counters["sim_time_s"] = sim_s / static_cast<double>(state.iterations());
  state.counters["real_time_factor"] = sim_s / wall_s;
  state.counters["rk45_steps"] = static_cast<double>(steps);
  state.counters["gravity_degree"] = gravity->degree();
  state.counters["landed"] = landed ? 1.0 : 0.0;
  state.SetLabel(gravity->description() + " | " + terrain->description());
}
BENCHMARK(BM_NominalLsamDescent)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(5.0);

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();

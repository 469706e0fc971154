// Navigation benchmarks (docs/performance.md, "Navigation filter"): one EKF
// IMU propagation step and one altimeter, velocimeter and TRN update (17
// states; the altimeter includes the range solve to the onboard map, here the
// ellipsoid), and a whole closed-loop run of data/scenarios/closed_loop_lsam
// through RunScenario (targeting, 100 Hz IMU, outputs written) beside the same
// scenario on perfect navigation, reporting each flight's real-time factor
// (simulated / wall seconds of the flight), and one keyframe of the
// sliding-window smoother (nav/smoother.h) with its solve. Counters: cpu_us per iteration
// from the process CPU time, so ratios hold on a loaded machine.

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <filesystem>
#include <memory>

#include "core/log.h"
#include "env/gravity.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "nav/ekf.h"
#include "nav/smoother.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace trnsim {
namespace {

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Fixture {
  std::unique_ptr<GravityModel> gravity = MakeGravityModel("builtin", 4);
  EllipsoidTerrain map;
  Ekf ekf{NavFilterConfig{}, *gravity, map};
  Eigen::Vector3d p, v;
  Fixture() {
    const Ellipsoid& E = Ellipsoid::Moon();
    p = E.CalcCartesian(Geodetic{0.0, 0.41, 2000.0});
    v = E.CalcRotationEnu(0.0, 0.41) * Eigen::Vector3d(50, 0, -10);
    Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Identity();
    ekf.Initialize(0.0, p, v, P);
  }
};

ImuMeasurement Imu(int64_t k) {
  ImuMeasurement m;
  m.sensor = "imu";
  m.valid = true;
  m.t = SimTime::FromMicroseconds(k * 10000);
  m.dt_s = 0.01;
  m.dv_B_mps = Eigen::Vector3d(0, 0, 0.02);
  m.accel_sigma_mps2 = Eigen::Vector3d::Constant(5e-3);
  return m;
}

void BM_EkfImuStep(benchmark::State& state) {
  Fixture f;
  int64_t k = 0;
  const double c0 = CpuSeconds();
  for (auto _ : state) f.ekf.Process(Imu(++k));
  state.counters["cpu_us"] = 1e6 * (CpuSeconds() - c0) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_EkfImuStep);

void BM_EkfAltimeterUpdate(benchmark::State& state) {
  Fixture f;
  int64_t k = 0;
  const double c0 = CpuSeconds();
  for (auto _ : state) {
    AltimeterMeasurement a;
    a.sensor = "altimeter";
    a.valid = true;
    a.t = SimTime::FromMicroseconds(++k * 10000);
    a.dir_M = -f.p.normalized();
    a.range_m = 2000.0;
    a.sigma_m = 1.0;
    f.ekf.Process(a);
  }
  state.counters["cpu_us"] = 1e6 * (CpuSeconds() - c0) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_EkfAltimeterUpdate);

void BM_EkfVelocimeterUpdate(benchmark::State& state) {
  Fixture f;
  int64_t k = 0;
  const double c0 = CpuSeconds();
  for (auto _ : state) {
    VelocimeterMeasurement m;
    m.sensor = "velocimeter";
    m.valid = true;
    m.t = SimTime::FromMicroseconds(++k * 10000);
    m.v_enu_mps = Eigen::Vector3d(50, 0, -10);
    m.sigma_mps = Eigen::Vector3d::Constant(0.03);
    f.ekf.Process(m);
  }
  state.counters["cpu_us"] = 1e6 * (CpuSeconds() - c0) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_EkfVelocimeterUpdate);

void BM_EkfTrnUpdate(benchmark::State& state) {
  Fixture f;
  int64_t k = 0;
  const double c0 = CpuSeconds();
  for (auto _ : state) {
    TrnFixMeasurement m;
    m.sensor = "nav_camera";
    m.valid = true;
    m.t = SimTime::FromMicroseconds(++k * 10000);
    m.p_MS_M = f.p;
    m.cov_p_M = Eigen::Matrix3d::Identity() * 25.0;
    f.ekf.Process(m);
  }
  state.counters["cpu_us"] = 1e6 * (CpuSeconds() - c0) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_EkfTrnUpdate);

// The smoother at its default window (20 keyframes at 2 Hz): each iteration
// feeds half a second of a 100 Hz IMU and a 5 Hz altimeter and velocimeter
// over the ellipsoid map, so one keyframe and one solve. solve_ms is the
// smoother's own timing of its solves (Ceres, re-linearisation, covariance).
void BM_SmootherKeyframe(benchmark::State& state) {
  std::unique_ptr<GravityModel> gravity = MakeGravityModel("builtin", 4);
  EllipsoidTerrain map;
  NavFilterConfig cfg;
  cfg.estimator = NavEstimator::kSmoother;
  Smoother sm(cfg, *gravity, map);
  const Ellipsoid& E = Ellipsoid::Moon();
  const Eigen::Vector3d p = E.CalcCartesian(Geodetic{0.0, 0.41, 2000.0});
  const Eigen::Vector3d v = E.CalcRotationEnu(0.0, 0.41) * Eigen::Vector3d(50, 0, -10);
  sm.Initialize(0.0, p, v, Eigen::Matrix<double, 6, 6>::Identity() * 100.0);
  int64_t k = 0;
  auto half_second = [&] {
    for (int i = 0; i < 50; ++i) {
      sm.Process(Imu(++k));
      if (k % 20 != 0) continue;
      const NavEstimate e = sm.CalcEstimate(k * 0.01);
      AltimeterMeasurement a;
      a.sensor = "altimeter";
      a.valid = true;
      a.t = SimTime::FromMicroseconds(k * 10000);
      a.dir_M = -e.p_MB_M.normalized();
      a.range_m = E.CalcGeodetic(e.p_MB_M).alt_m;
      a.sigma_m = 1.0;
      sm.Process(a);
      VelocimeterMeasurement m;
      m.sensor = "velocimeter";
      m.valid = true;
      m.t = a.t;
      // Measurements that agree with the estimate: accepted, so every
      // keyframe has new factors and is solved.
      const Geodetic g = E.CalcGeodetic(e.p_MB_M);
      m.v_enu_mps = E.CalcRotationEnu(g.lat_rad, g.lon_rad).transpose() * e.v_MB_M;
      m.sigma_mps = Eigen::Vector3d::Constant(0.03);
      sm.Process(m);
    }
  };
  for (int i = 0; i < 40; ++i) half_second();  // fill the window
  const SmootherStats s0 = sm.stats();
  const double c0 = CpuSeconds();
  for (auto _ : state) half_second();
  const SmootherStats& s1 = sm.stats();
  state.counters["cpu_us"] = 1e6 * (CpuSeconds() - c0) / static_cast<double>(state.iterations());
  state.counters["solve_ms"] =
      1e3 * (s1.solve_seconds - s0.solve_seconds) / static_cast<double>(s1.solves - s0.solves);
  state.counters["window"] = s1.window;
  state.counters["iterations_per_solve"] = static_cast<double>(s1.iterations - s0.iterations) /
                                           static_cast<double>(s1.solves - s0.solves);
  state.counters["solves_per_iter"] =
      static_cast<double>(s1.solves - s0.solves) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SmootherKeyframe)->Unit(benchmark::kMillisecond);

// A whole run (arg 1: the EKF, 2: the smoother, 0: perfect navigation).
void BM_ClosedLoopRun(benchmark::State& state) {
  ScenarioConfig sc =
      LoadScenarioFile(std::filesystem::path(TRNSIM_SOURCE_DIR) /
                       (state.range(0) == 2 ? "data/scenarios/closed_loop_lsam_smoother.yaml"
                                            : "data/scenarios/closed_loop_lsam.yaml"));
  if (state.range(0) == 0) sc.nav_mode = NavMode::kPerfect;
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "trnsim_nav_bench_run";
  InitLogging("warn");
  double sim_s = 0.0, wall_s = 0.0, cpu_s = 0.0;
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    const double c0 = CpuSeconds();
    const RunSummary r = RunScenario(sc, out, RunOptions{0.0});
    cpu_s += CpuSeconds() - c0;
    sim_s += r.flight.final_state.t_s;
    wall_s += r.flight_wall_time_s;
  }
  std::filesystem::remove_all(out);
  state.counters["real_time_factor"] = sim_s / wall_s;
  state.counters["flight_wall_s"] = wall_s / static_cast<double>(state.iterations());
  state.counters["run_cpu_s"] = cpu_s / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ClosedLoopRun)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();

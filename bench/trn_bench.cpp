// TRN registration benchmarks and robustness table (docs/performance.md,
// "Terrain-relative navigation").
//
// BM_Register/<method>: time to register one 1024 x 1024 frame against a
// 1536 x 1536 map (6.1 km of procedural terrain at 4 m/px; the map's features
// are computed once, before timing, as the map database would keep them), on
// one core (RegistrationConfig::threads = 1). The frame shows the same
// terrain under a sun 30 deg away in azimuth and 10 deg lower, rotated by
// 20 deg, 0.9 map px per image px, with noise. Counters: cpu_ms (process CPU
// time per frame), err_px (largest error of the homography over the inner
// 80 % of the frame, map px), ok.
//
// BM_Robustness/<case>/<method>: one registration per case (sun offsets,
// rotation, scale, noise, blur, partial overlap) of a 512 x 512 frame; ok
// and err_px are the table's entries.
//
// Run: bench_trn --benchmark_counters_tabular=true

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "tests/trn/trn_test_scene.h"
#include "trn/registration.h"

namespace trnsim::trn {
namespace {

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Scene {
  std::unique_ptr<MapDatabase> map;                // sun az 90, el 25
  std::vector<std::unique_ptr<MapDatabase>> suns;  // the image's suns
};

const Scene& GetScene() {
  static const Scene s = [] {
    Scene sc;
    const auto terrain = testing::MakeTestTerrain(11, 6400.0, 4.0);
    sc.map = std::make_unique<MapDatabase>(
        RenderMapDatabase(*terrain, testing::TestMapConfig(6144.0, 4.0, 90, 25)));
    for (auto [az, el] : {std::pair{120.0, 15.0}, std::pair{60.0, 35.0}, std::pair{90.0, 25.0}}) {
      sc.suns.push_back(std::make_unique<MapDatabase>(
          RenderMapDatabase(*terrain, testing::TestMapConfig(6144.0, 4.0, az, el))));
    }
    return sc;
  }();
  return s;
}

const std::vector<RegistrationMethod> kMethods = {
    RegistrationMethod::kOrb, RegistrationMethod::kAkaze, RegistrationMethod::kSift,
    RegistrationMethod::kNcc, RegistrationMethod::kAuto};

ImageRegistrar& Registrar() {
  static ImageRegistrar r(GetScene().map->CalcMapImage());
  return r;
}

void BM_Register(benchmark::State& state, RegistrationMethod method) {
  const Scene& s = GetScene();
  const int n = 1024;
  const Eigen::Matrix3d H = testing::MakeHomography(n, n, {768.0, 760.0}, 20 * kDegToRad, 0.9);
  const GrayImage img = testing::WarpFromMap(s.suns[0]->CalcMapImage(), H, n, n, 0.004, 5);
  ImageRegistrar& reg = Registrar();
  RegistrationResult r = reg.Register(img, {}, method);  // map features, before timing
  const double c0 = CpuSeconds();
  for (auto _ : state) {
    r = reg.Register(img, {}, method);
    benchmark::DoNotOptimize(r);
  }
  state.counters["cpu_ms"] = 1e3 * (CpuSeconds() - c0) / state.iterations();
  state.counters["ok"] = r.ok();
  state.counters["err_px"] = r.ok() ? testing::MaxHomographyError(r.H_map_image, H, n, n) : -1;
  state.SetLabel(r.ok() ? RegistrationMethodToString(r.method) : r.reason.substr(0, 60));
}

struct Case {
  std::string name;
  int sun;  // index into Scene::suns
  double theta_deg, scale;
  double noise, cx, cy;
  int blur;
};

const std::vector<Case>& Cases() {
  static const std::vector<Case> c = {
      {"sun_az+30_el-10", 0, 10, 1.0, 0.0, 760, 770, 0},
      {"sun_az-30_el+10", 1, -10, 1.0, 0.0, 760, 770, 0},
      {"rot+40", 2, 40, 1.0, 0.0, 760, 770, 0},
      {"rot-40", 2, -40, 1.0, 0.0, 760, 770, 0},
      {"scale0.6", 2, 5, 0.6, 0.0, 760, 770, 0},
      {"scale1.25", 2, 5, 1.25, 0.0, 760, 770, 0},
      {"noise", 2, 5, 1.0, 0.006, 760, 770, 0},
      {"blur", 2, 5, 1.0, 0.0, 760, 770, 2},
      {"overlap50%", 2, 5, 1.0, 0.0, 1536 - 1, 770, 0},
      {"all", 0, 30, 0.75, 0.01, 760, 770, 1},
  };
  return c;
}

void BM_Robustness(benchmark::State& state, int case_index, RegistrationMethod method) {
  const Scene& s = GetScene();
  const Case& c = Cases()[case_index];
  const int n = 512;
  const Eigen::Matrix3d H =
      testing::MakeHomography(n, n, {c.cx, c.cy}, c.theta_deg * kDegToRad, c.scale);
  GrayImage img = testing::WarpFromMap(s.suns[c.sun]->CalcMapImage(), H, n, n, c.noise, 9);
  img = testing::Blur(img, c.blur);
  ImageRegistrar& reg = Registrar();
  RegistrationResult r;
  for (auto _ : state) {
    r = reg.Register(img, {}, method);
    benchmark::DoNotOptimize(r);
  }
  state.counters["ok"] = r.ok();
  state.counters["err_px"] = r.ok() ? testing::MaxHomographyError(r.H_map_image, H, n, n) : -1;
  state.counters["ms"] = r.runtime_ms;
  state.SetLabel(r.ok() ? RegistrationMethodToString(r.method) : r.reason.substr(0, 60));
}

const int kRegistered = [] {
  for (RegistrationMethod m : kMethods) {
    benchmark::RegisterBenchmark(("BM_Register/" + RegistrationMethodToString(m)).c_str(),
                                 BM_Register, m)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(1.0);
  }
  for (int i = 0; i < static_cast<int>(Cases().size()); ++i) {
    for (RegistrationMethod m : kMethods) {
      benchmark::RegisterBenchmark(
          ("BM_Robustness/" + Cases()[i].name + "/" + RegistrationMethodToString(m)).c_str(),
          BM_Robustness, i, m)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
  return 0;
}();

}  // namespace
}  // namespace trnsim::trn

BENCHMARK_MAIN();

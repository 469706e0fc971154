// LIDAR and ray-casting benchmarks, figures in docs/performance.md:
//  - a 512 x 512 downward frustum (20 deg FOV, from 1 km) over a 2049 x 2049
//    heightfield (1 m posts): rays per second through our sensor path
//    (EmbreeScene::CastRays: double rays in, float packets of 16, double
//    refinement, RayHit out) side by side with a bare Embree loop over the
//    very same RTCScene (rtcIntersect16 packets and rtcIntersect1 single rays
//    from pre-built float rays, only tfar kept), on one and two threads;
//  - a 128 x 128 flash-LIDAR frame with 4 sub-rays per pixel: time per frame.
// Run with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// and report medians with the machine's load (`uptime`).

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "render/embree_scene.h"
#include "sensors/flash_lidar.h"

namespace trnsim {
namespace {

constexpr int kPosts = 2049;
constexpr int kImage = 512;

struct Fixture {
  LandingFrame L{0.3, 0.4};
  std::unique_ptr<EmbreeScene> scene;           // default config (triangles, refined where needed)
  std::unique_ptr<EmbreeScene> scene_bilinear;  // bilinear refinement (matches the ray-march)
  std::vector<Ray> rays;
  // The same rays as float SoA in the scene frame G, for the bare loop.
  std::vector<float> ox, oy, oz, dx, dy, dz;

  Fixture() {
    // 2049 x 2049 posts, 1 m apart, centred on the site; rolling heights.
    const Ellipsoid& e = Ellipsoid::Moon();
    const double sl = std::sin(L.lat_rad());
    const double w = 1 - e.e2() * sl * sl;
    GeoGrid g;
    g.rows = g.cols = kPosts;
    g.dlat_rad = -1.0 / (e.a() * (1 - e.e2()) / (w * std::sqrt(w)));
    g.dlon_rad = 1.0 / (e.a() / std::sqrt(w) * std::cos(L.lat_rad()));
    g.lat0_rad = L.lat_rad() - 0.5 * (kPosts - 1) * g.dlat_rad;
    g.lon0_rad = L.lon_rad() - 0.5 * (kPosts - 1) * g.dlon_rad;
    std::vector<double> h(static_cast<size_t>(kPosts) * kPosts);
    for (int r = 0; r < kPosts; ++r) {
      for (int c = 0; c < kPosts; ++c) {
        h[static_cast<size_t>(r) * kPosts + c] =
            3.0 * std::sin(0.031 * r) * std::cos(0.027 * c) + 0.4 * std::sin(0.31 * r + 0.17 * c);
      }
    }
    EmbreeSceneConfig bil;
    bil.surface = SurfaceModel::kBilinear;
    scene_bilinear = std::make_unique<EmbreeScene>(std::vector<SceneLayer>{{"bench", g, 0}},
                                                   std::vector<std::vector<double>>{h}, bil);
    scene = std::make_unique<EmbreeScene>(std::vector<SceneLayer>{{"bench", g, 0}},
                                          std::vector<std::vector<double>>{std::move(h)});
    const double f = 0.5 * kImage / std::tan(10.0 * kDegToRad);
    const Eigen::Vector3d o_M = L.ToM({0, 0, 1000});
    for (int i = 0; i < kImage; ++i) {
      for (int j = 0; j < kImage; ++j) {
        const Eigen::Vector3d d_L((j + 0.5 - 0.5 * kImage) / f, -(i + 0.5 - 0.5 * kImage) / f, -1);
        Ray r;
        r.origin_M = o_M;
        r.dir_M = (L.R_ML() * d_L).normalized();
        rays.push_back(r);
        const Eigen::Vector3d og = o_M - scene->p_MG_M();
        ox.push_back(static_cast<float>(og.x()));
        oy.push_back(static_cast<float>(og.y()));
        oz.push_back(static_cast<float>(og.z()));
        dx.push_back(static_cast<float>(r.dir_M.x()));
        dy.push_back(static_cast<float>(r.dir_M.y()));
        dz.push_back(static_cast<float>(r.dir_M.z()));
      }
    }
  }
};

Fixture& GetFixture() {
  static Fixture f;
  return f;
}

// Splits [0, n) into chunks of 1024 over `threads` threads.
template <typename Work>
void Parallel(size_t n, int threads, const Work& work) {
  std::atomic<size_t> next{0};
  auto run = [&] {
    for (size_t b = next.fetch_add(1024); b < n; b = next.fetch_add(1024))
      work(b, std::min(n, b + 1024));
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(run);
  run();
  for (auto& t : pool) t.join();
}

void BM_BareEmbree16(benchmark::State& state) {
  Fixture& fx = GetFixture();
  const int threads = static_cast<int>(state.range(0));
  auto* scene = static_cast<RTCScene>(fx.scene->native_scene());
  std::vector<float> tfar(fx.rays.size());
  for (auto _ : state) {
    Parallel(fx.rays.size(), threads, [&](size_t b, size_t e) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[16];
      for (size_t i0 = b; i0 < e; i0 += 16) {
        for (int k = 0; k < 16; ++k) {
          const size_t i = i0 + k;
          valid[k] = i < e ? -1 : 0;
          if (i >= e) continue;
          rh.ray.org_x[k] = fx.ox[i];
          rh.ray.org_y[k] = fx.oy[i];
          rh.ray.org_z[k] = fx.oz[i];
          rh.ray.dir_x[k] = fx.dx[i];
          rh.ray.dir_y[k] = fx.dy[i];
          rh.ray.dir_z[k] = fx.dz[i];
          rh.ray.tnear[k] = 0.0f;
          rh.ray.tfar[k] = INFINITY;
          rh.ray.time[k] = 0.0f;
          rh.ray.mask[k] = 0xFFFFFFFFu;
          rh.ray.id[k] = k;
          rh.ray.flags[k] = 0;
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, scene, &ctx, &rh);
        for (int k = 0; k < 16 && i0 + k < e; ++k) tfar[i0 + k] = rh.ray.tfar[k];
      }
    });
    benchmark::DoNotOptimize(tfar.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(fx.rays.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_BareEmbree1(benchmark::State& state) {
  Fixture& fx = GetFixture();
  const int threads = static_cast<int>(state.range(0));
  auto* scene = static_cast<RTCScene>(fx.scene->native_scene());
  std::vector<float> tfar(fx.rays.size());
  for (auto _ : state) {
    Parallel(fx.rays.size(), threads, [&](size_t b, size_t e) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      for (size_t i = b; i < e; ++i) {
        RTCRayHit rh;
        rh.ray.org_x = fx.ox[i];
        rh.ray.org_y = fx.oy[i];
        rh.ray.org_z = fx.oz[i];
        rh.ray.dir_x = fx.dx[i];
        rh.ray.dir_y = fx.dy[i];
        rh.ray.dir_z = fx.dz[i];
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = INFINITY;
        rh.ray.time = 0.0f;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        tfar[i] = rh.ray.tfar;
      }
    });
    benchmark::DoNotOptimize(tfar.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(fx.rays.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_SensorPathCastRays(benchmark::State& state) {
  Fixture& fx = GetFixture();
  const int threads = static_cast<int>(state.range(0));
  const EmbreeScene& scene = state.range(1) == 0 ? *fx.scene : *fx.scene_bilinear;
  std::vector<RayHit> hits;
  for (auto _ : state) {
    scene.CastRays(fx.rays, &hits, threads);
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(fx.rays.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_FlashLidarFrame128x4(benchmark::State& state) {
  Fixture& fx = GetFixture();
  fx.scene->set_num_threads(static_cast<int>(state.range(0)));
  FlashLidarConfig c;  // 128 x 128, 20 deg, 4 sub-rays
  c.dropout_probability = 0.001;
  FlashLidar lidar(c, Rng(1));
  Eigen::Matrix3d R_LS;
  R_LS << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Pose X_MS = MakePose(fx.L.R_ML() * R_LS, fx.L.ToM({0, 0, 500}));
  int valid = 0;
  for (auto _ : state) {
    const FlashLidarFrame f = lidar.CalcFrameAt(X_MS, SimTime(), *fx.scene);
    valid = f.valid_count();
  }
  fx.scene->set_num_threads(1);
  state.counters["valid_pixels"] = valid;
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_BareEmbree16)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
// Args: threads, surface (0 = default config: triangles; 1 = bilinear).
BENCHMARK(BM_SensorPathCastRays)
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_BareEmbree1)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FlashLidarFrame128x4)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();

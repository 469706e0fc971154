// Camera rendering benchmarks (docs/performance.md, "Camera rendering"):
// frames per second of the EGL renderer at 1024x1024 and 512x512 with sun
// shadows, side by side in the same process with a bare EGL draw of the same
// mesh (same level selection, culling, shadow pass and read-back, trivial
// shaders), the ray-cast renderer (Embree packets, tiles per thread) of the
// same pose at 1 and 2 threads and with 4 samples per pixel, and a baseline
// ray-cast loop casting one ray at a time (CastRay per primary and per shadow
// ray, rows split over 2 threads), and the floor: bare Embree packets for the
// frame's primary and shadow rays, with none of our code per ray. Counters:
// cpu_ms is the process CPU time per frame (all threads, getrusage), so
// ratios hold on a loaded machine.
//
// Terrain: an analytic 2 km x 2 km site (hills, 30 paraboloid craters) meshed
// at 2 m posts (1M posts, 64-quad tiles), and an Embree scene of the same 2 m
// posts; camera 1 km above the site,
// looking 20 deg off nadir, 30 deg field of view, sun 15 deg up (crater
// floors in shadow).
// Run with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true.

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <thread>
#include <vector>

#include <embree3/rtcore.h>

#include "bench/bench_worlds.h"
#include "core/frames.h"
#include "env/terrain_stack.h"
#include "env/world_detail.h"
#include "render/detail_scene.h"
#include "render/embree_scene.h"
#include "render/gl_renderer.h"
#include "render/raycast_renderer.h"
#include "render/terrain_mesh.h"
#include "tests/render/camera_test_terrains.h"

namespace trnsim {
namespace {

const LandingFrame& Site() {
  static const LandingFrame L(-8.0 * kDegToRad, 25.0 * kDegToRad);
  return L;
}

double CrateredHills(double x, double y) {
  double h = testing::SmoothHills(x, y);
  for (int k = 0; k < 30; ++k) {
    const double cx = -900.0 + 61.0 * ((k * 7) % 30), cy = -900.0 + 59.0 * ((k * 13) % 30);
    const double R = 15.0 + 3.0 * (k % 11);
    h += testing::ParaboloidCrater(x - cx, y - cy, R, 0.2 * R);
  }
  return h;
}

struct BenchScene {
  testing::LocalFunctionTerrain terrain{Site(), CrateredHills, 1100.0, 1.0, "cratered hills"};
  TerrainMesh mesh;
  std::unique_ptr<GlRenderer> gl;
  std::unique_ptr<EmbreeScene> embree;
  BenchScene() : mesh(TerrainMesh::Build(terrain, Site(), MeshConfig())) {
    gl = MakeGlRenderer(mesh, nullptr);
    EmbreeSceneConfig ec;
    ec.num_threads = 2;
    // The mesh's posts: one layer of 2 m posts over the mesh's 2 km square
    // (the local layer alone, without the base layer over the whole terrain).
    std::vector<SceneLayer> layers =
        PlanSceneLayers(terrain, Site(), {LocalLayerSpec{1024.0, 2.0}}, 0.0, 16'000'000);
    SceneLayer local = *std::min_element(
        layers.begin(), layers.end(), [](const SceneLayer& a, const SceneLayer& b) {
          return int64_t{a.grid.rows} * a.grid.cols < int64_t{b.grid.rows} * b.grid.cols;
        });
    local.layer_id = 0;
    embree = std::make_unique<EmbreeScene>(terrain, std::vector<SceneLayer>{local}, ec);
  }
  static TerrainMeshConfig MeshConfig() {
    TerrainMeshConfig c;
    c.half_width_m = 1024.0;
    c.finest_spacing_m = 2.0;
    c.tile_quads = 64;
    return c;
  }
};

BenchScene& Scene() {
  static BenchScene* s = new BenchScene();
  return *s;
}

RenderView View(int size) {
  RenderView v;
  v.X_MC = Site().X_ML() * MakeViewPoseInL({0.0, -300.0, 1100.0}, 20.0 * kDegToRad, 0.0, 0.0);
  v.width = v.height = size;
  v.fx = v.fy = 0.5 * size / std::tan(15.0 * kDegToRad);
  v.cx = v.cy = 0.5 * (size - 1);
  v.near_m = 1.0;
  return v;
}

RenderLighting Light() {
  RenderLighting l;
  const double az = 250.0 * kDegToRad, el = 15.0 * kDegToRad;
  l.to_sun_M = Site().R_ML() * Eigen::Vector3d(std::sin(az) * std::cos(el),
                                               std::cos(az) * std::cos(el), std::sin(el));
  return l;
}

double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// CPU milliseconds per iteration since `cpu0_s`.
void SetCpuCounter(benchmark::State& state, double cpu0_s) {
  state.counters["cpu_ms"] =
      1e3 * (ProcessCpuSeconds() - cpu0_s) / std::max<double>(1.0, state.iterations());
}

// Baseline: one CastRay per primary and per shadow ray, rows over `threads`,
// the same shading; the ray-cast renderer's output for samples_per_pixel 1
// without shading normals.
RenderedImage RenderOneRayAtATime(const RayCaster& caster, const RenderView& view,
                                  const RenderLighting& lighting, int threads) {
  RenderedImage img;
  img.width = view.width;
  img.height = view.height;
  const size_t n = static_cast<size_t>(view.width) * view.height;
  img.radiance.assign(n, 0.0f);
  img.visibility.assign(n, 0.0f);
  img.depth_m.assign(n, std::numeric_limits<float>::quiet_NaN());
  const Eigen::Matrix3d R_MC = view.X_MC.linear();
  const Eigen::Vector3d to_sun_M = lighting.to_sun_M.normalized();
  auto rows = [&](int r0, int r1) {
    for (int v = r0; v < r1; ++v) {
      for (int u = 0; u < view.width; ++u) {
        const Eigen::Vector3d d_C = view.CalcRayDirection_C(u, v);
        Ray ray;
        ray.origin_M = view.X_MC.translation();
        ray.dir_M = R_MC * d_C;
        const RayHit hit = caster.CastRay(ray);
        const double depth = hit.range_m * d_C.z();
        if (!hit.hit || !(depth >= view.near_m)) continue;
        const size_t i = static_cast<size_t>(v) * view.width + u;
        const Eigen::Vector3d normal = hit.normal_M.normalized();
        double vis = normal.dot(to_sun_M) > 0.0 ? 1.0 : 0.0;
        if (vis > 0.0 && lighting.shadows) {
          Ray shadow;
          shadow.origin_M = hit.p_MQ_M + std::max(0.02, 1e-5 * hit.range_m) * normal;
          shadow.dir_M = to_sun_M;
          if (caster.CastRay(shadow).hit) vis = 0.0;
        }
        img.depth_m[i] = static_cast<float>(depth);
        img.visibility[i] = static_cast<float>(vis);
        img.radiance[i] = static_cast<float>(CalcRadianceFactor(
            lighting.photometry, lighting.photometry.albedo, normal, to_sun_M, -ray.dir_M, vis));
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back(rows, view.height * t / threads, view.height * (t + 1) / threads);
  }
  for (std::thread& th : pool) th.join();
  return img;
}

void BM_GlFrameWithShadows(benchmark::State& state) {
  BenchScene& s = Scene();
  const RenderView view = View(static_cast<int>(state.range(0)));
  const RenderLighting light = Light();
  int lit = 0;
  s.gl->Render(view, light);  // warm
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    const RenderedImage img = s.gl->Render(view, light);
    lit = img.CountLit();
    benchmark::DoNotOptimize(img.radiance.data());
  }
  SetCpuCounter(state, cpu0);
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = static_cast<double>(s.gl->last_stats().triangles);
  state.counters["shadow_triangles"] = static_cast<double>(s.gl->last_stats().shadow_triangles);
  state.counters["lit_fraction"] = static_cast<double>(lit) / (view.width * view.height);
}

void BM_BareEglDraw(benchmark::State& state) {
  BenchScene& s = Scene();
  const RenderView view = View(static_cast<int>(state.range(0)));
  const bool shadow_pass = state.range(1) != 0;
  const Eigen::Vector3d sun = Light().to_sun_M;
  for (auto _ : state) benchmark::DoNotOptimize(s.gl->DrawBare(view, sun, shadow_pass));
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Args: image size, threads, samples per pixel, shadow rays (1) or not (0).
void BM_RayCastFrame(benchmark::State& state) {
  BenchScene& s = Scene();
  const RenderView view = View(static_cast<int>(state.range(0)));
  RenderLighting light = Light();
  light.shadows = state.range(3) != 0;
  RayCastRendererConfig rc;
  rc.threads = static_cast<int>(state.range(1));
  rc.samples_per_pixel = static_cast<int>(state.range(2));
  RayCastRenderer ref(*s.embree, Site(), nullptr, rc);
  RenderedImage img = ref.Render(view, light);  // warm
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    img = ref.Render(view, light);
    benchmark::DoNotOptimize(img.radiance.data());
  }
  SetCpuCounter(state, cpu0);
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["lit_fraction"] = static_cast<double>(img.CountLit()) / (view.width * view.height);
  if (rc.threads != 2 || rc.samples_per_pixel != 1 || !light.shadows) return;
  // Agreement of the EGL frame with this reference (same pose and lighting).
  const RenderedImage gl = s.gl->Render(view, light);
  double worst_depth = 0.0, sum2 = 0.0;
  int lit = 0;
  std::vector<double> abs_err;
  for (size_t i = 0; i < img.depth_m.size(); ++i) {
    if (!std::isfinite(img.depth_m[i]) || !std::isfinite(gl.depth_m[i])) continue;
    worst_depth =
        std::max(worst_depth, std::abs(double{gl.depth_m[i]} - img.depth_m[i]) / img.depth_m[i]);
    if (img.visibility[i] > 0.5f && gl.visibility[i] > 0.5f) {
      const double e = (gl.radiance[i] - img.radiance[i]) / img.radiance[i];
      sum2 += e * e;
      abs_err.push_back(std::abs(e));
      ++lit;
    }
  }
  // Median and 95th percentile: the RMS is dominated by crater rims, where
  // Embree's bilinear-patch normals and the mesh's terrain normals differ.
  std::sort(abs_err.begin(), abs_err.end());
  if (!abs_err.empty()) {
    state.counters["if_p50_rel"] = abs_err[abs_err.size() / 2];
    state.counters["if_p95_rel"] = abs_err[abs_err.size() * 95 / 100];
  }
  state.counters["depth_max_rel"] = worst_depth;
  state.counters["if_rms_rel"] = lit > 0 ? std::sqrt(sum2 / lit) : -1.0;
}

void BM_OneRayAtATime(benchmark::State& state) {
  BenchScene& s = Scene();
  const RenderView view = View(static_cast<int>(state.range(0)));
  const RenderLighting light = Light();
  RenderedImage img;
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    img = RenderOneRayAtATime(*s.embree, view, light, 2);
    benchmark::DoNotOptimize(img.radiance.data());
  }
  SetCpuCounter(state, cpu0);
  state.counters["lit_fraction"] = static_cast<double>(img.CountLit()) / (view.width * view.height);
}

// The floor: bare Embree packets for the frame's rays, with none of our code
// per ray. Primary rays of BM_RayCastFrame/1024 in the same 4 x 4 pixel
// packets (32 px tiles), then the shadow rays of the pixels the sun faces (the
// geometric normal, from Embree's float hit), timed separately. Arg: 0 primary
// rays, 1 shadow rays; one thread.
struct BareRays {
  std::vector<float> ox, oy, oz, dx, dy, dz;
  void Push(const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
    ox.push_back(o.x()), oy.push_back(o.y()), oz.push_back(o.z());
    dx.push_back(d.x()), dy.push_back(d.y()), dz.push_back(d.z());
  }
  size_t size() const { return ox.size(); }
};

void LoadBare(const BareRays& b, size_t i0, size_t n, RTCRay16* r, int* valid) {
  for (size_t k = 0; k < 16; ++k) {
    valid[k] = k < n ? -1 : 0;
    if (k >= n) continue;
    const size_t i = i0 + k;
    r->org_x[k] = b.ox[i], r->org_y[k] = b.oy[i], r->org_z[k] = b.oz[i];
    r->dir_x[k] = b.dx[i], r->dir_y[k] = b.dy[i], r->dir_z[k] = b.dz[i];
    r->tnear[k] = 0.0f;
    r->tfar[k] = std::numeric_limits<float>::infinity();
    r->time[k] = 0.0f;
    r->mask[k] = 0xFFFFFFFFu;
    r->id[k] = static_cast<unsigned>(k);
    r->flags[k] = 0;
  }
}

// Casts b's rays (intersect or occluded); returns hits (or occluded rays).
size_t CastBare(RTCScene scene, const BareRays& b, bool occluded, std::vector<float>* tfar) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  size_t count = 0;
  tfar->resize(b.size());
  for (size_t i0 = 0; i0 < b.size(); i0 += 16) {
    const size_t n = std::min<size_t>(16, b.size() - i0);
    LoadBare(b, i0, n, &rh.ray, valid);
    if (occluded) {
      rtcOccluded16(valid, scene, &ctx, &rh.ray);
      for (size_t k = 0; k < n; ++k) count += rh.ray.tfar[k] < 0.0f ? 1 : 0;
    } else {
      for (size_t k = 0; k < 16; ++k) rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect16(valid, scene, &ctx, &rh);
      for (size_t k = 0; k < n; ++k) count += rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    }
    for (size_t k = 0; k < n; ++k) (*tfar)[i0 + k] = rh.ray.tfar[k];
  }
  return count;
}

void BM_BareEmbreeFrameRays(benchmark::State& state) {
  BenchScene& s = Scene();
  const RenderView view = View(1024);
  auto scene = static_cast<RTCScene>(s.embree->native_scene());
  const Eigen::Vector3d o_G = view.X_MC.translation() - s.embree->p_MG_M();
  BareRays primary;
  for (int tv = 0; tv < view.height; tv += 32) {
    for (int tu = 0; tu < view.width; tu += 32) {
      for (int bv = tv; bv < tv + 32; bv += 4) {
        for (int bu = tu; bu < tu + 32; bu += 4) {
          for (int v = bv; v < bv + 4; ++v) {
            for (int u = bu; u < bu + 4; ++u) {
              primary.Push(o_G.cast<float>(),
                           (view.X_MC.linear() * view.CalcRayDirection_C(u, v)).cast<float>());
            }
          }
        }
      }
    }
  }
  // Shadow rays from the primary hits the sun faces.
  std::vector<float> tfar;
  BareRays shadow;
  {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    const Eigen::Vector3f sun = Light().to_sun_M.normalized().cast<float>();
    for (size_t i0 = 0; i0 < primary.size(); i0 += 16) {
      LoadBare(primary, i0, 16, &rh.ray, valid);
      for (size_t k = 0; k < 16; ++k) rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect16(valid, scene, &ctx, &rh);
      for (size_t k = 0; k < 16; ++k) {
        if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
        Eigen::Vector3f n(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
        n.normalize();
        const Eigen::Vector3f d(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
        if (n.dot(d) > 0) n = -n;
        if (n.dot(sun) <= 0) continue;
        const Eigen::Vector3f o(rh.ray.org_x[k], rh.ray.org_y[k], rh.ray.org_z[k]);
        shadow.Push(o + rh.ray.tfar[k] * d + 0.02f * n, sun);
      }
    }
  }
  const bool occluded = state.range(0) != 0;
  const BareRays& rays = occluded ? shadow : primary;
  size_t count = 0;
  for (auto _ : state) {
    count = CastBare(scene, rays, occluded, &tfar);
    benchmark::DoNotOptimize(tfar.data());
  }
  state.counters["rays"] = static_cast<double>(rays.size());
  state.counters["hit_fraction"] = static_cast<double>(count) / rays.size();
  state.counters["ns_per_ray"] =
      benchmark::Counter(static_cast<double>(rays.size()) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_GlFrameWithShadows)->Arg(1024)->Arg(512)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BareEglDraw)
    ->Args({1024, 1})
    ->Args({512, 1})
    ->Args({1024, 0})
    ->Args({512, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_RayCastFrame)
    ->Args({1024, 2, 1, 1})
    ->Args({1024, 1, 1, 1})
    ->Args({1024, 1, 1, 0})
    ->Args({512, 2, 1, 1})
    ->Args({1024, 2, 4, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_OneRayAtATime)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BareEmbreeFrameRays)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// A camera frame over a world (render/detail_scene.h): the frame's rings at
// half its GSD (Prepare) and a shadowed 512^2 ray-cast render, nadir from
// 1 km. Arg 1: cold tiles (each frame 5 km further along the detail's
// track, where no tile was made); arg 0: warm tiles (the same ground each
// frame, the rings rebuilt from the cache). data/terrain/world_nominal.yaml's
// detail layer.
void BM_WorldFrame(benchmark::State& state) {
  const bool cold = state.range(0) != 0;
  WorldDetailConfig c = NominalDetail();
  c.cache_mb = 2048;
  TerrainStack world;
  world.AddLayer(std::make_unique<WorldDetailTerrain>(c), {BlendMode::kAdd, 2000.0});
  const LandingFrame L(0.0, 23.5 * kDegToRad);
  const EmbreeScene outer(world, PlanSceneLayers(world, L, {}, 0.25, 4'000'000));
  RayCastRendererConfig rc;
  rc.threads = 2;
  RenderLighting light = Light();
  int k = 0;
  double rings_s = 0.0;
  if (!cold) {  // the tiles of the ground every frame sees
    RenderView v = View(512);
    v.X_MC = L.X_ML() * MakeViewPoseInL({-10000.0, 0.0, 1000.0}, 0.0, 0.0, 0.0);
    DetailScene scene(world, outer);
    scene.Prepare(CalcSensorDetailView(v.X_MC.linear(), v.X_MC.translation(), 30 * kDegToRad,
                                       30 * kDegToRad, 512, 512, outer, world.resolution_m()));
    RayCastRenderer(scene, L, nullptr, rc).Render(v, light);
  }
  for (auto _ : state) {
    const double east = cold ? -10000.0 - 5000.0 * k++ : -10000.0;
    RenderView v = View(512);
    v.X_MC = L.X_ML() * MakeViewPoseInL({east, 0.0, 1000.0}, 0.0, 0.0, 0.0);
    DetailScene scene(world, outer);
    const auto t0 = std::chrono::steady_clock::now();
    scene.Prepare(CalcSensorDetailView(v.X_MC.linear(), v.X_MC.translation(), 30 * kDegToRad,
                                       30 * kDegToRad, 512, 512, outer, world.resolution_m()));
    rings_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    RayCastRenderer r(scene, L, nullptr, rc);
    const RenderedImage img = r.Render(v, light);
    benchmark::DoNotOptimize(img.radiance.data());
  }
  state.counters["rings_ms"] = 1e3 * rings_s / std::max<double>(1.0, state.iterations());
}
BENCHMARK(BM_WorldFrame)
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(6)
    ->UseRealTime();

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();

// The EGL renderer against the ray-cast reference and closed forms. These run
// on Mesa llvmpipe through EGL surfaceless on CPU-only machines (not skipped).

#include "render/gl_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "core/errors.h"
#include "core/frames.h"
#include "render/ray_march.h"
#include "render/raycast_renderer.h"
#include "render/terrain_mesh.h"
#include "tests/render/camera_test_terrains.h"

namespace trnsim {
namespace {

using testing::LocalFunctionTerrain;

constexpr double kDepthRelTol = 0.005;     // issue: 0.5 % at every valid pixel
constexpr double kIntensityRmsTol = 0.02;  // issue: 2 % RMS on lit pixels
constexpr double kShadowEdgeTolPx = 1.0;   // issue: 1 pixel

const LandingFrame& Site() {
  static const LandingFrame L(10.0 * kDegToRad, 20.0 * kDegToRad);
  return L;
}

Eigen::Vector3d SunInM(double az_deg, double el_deg) {
  const double az = az_deg * kDegToRad, el = el_deg * kDegToRad;
  const Eigen::Vector3d s_L(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
  return Site().R_ML() * s_L;
}

RenderView MakeView(const Eigen::Vector3d& p_LC_L, double roll_deg, double pitch_deg, int w, int h,
                    double hfov_deg) {
  RenderView v;
  v.X_MC = Site().X_ML() * MakeViewPoseInL(p_LC_L, roll_deg * kDegToRad, pitch_deg * kDegToRad, 0);
  v.width = w;
  v.height = h;
  v.fx = v.fy = 0.5 * w / std::tan(0.5 * hfov_deg * kDegToRad);
  v.cx = 0.5 * (w - 1);
  v.cy = 0.5 * (h - 1);
  v.near_m = 1.0;
  return v;
}

struct HillsScene {
  LocalFunctionTerrain terrain{Site(), testing::SmoothHills, 400.0, 1.0, "smooth hills"};
  TerrainMesh mesh;
  std::unique_ptr<GlRenderer> gl;
  TerrainRayMarcher marcher{terrain};
  HillsScene() : mesh(TerrainMesh::Build(terrain, Site(), MeshConfig())) {
    gl = MakeGlRenderer(mesh, nullptr);
  }
  static TerrainMeshConfig MeshConfig() {
    TerrainMeshConfig c;
    c.half_width_m = 320.0;
    c.finest_spacing_m = 2.0;
    c.tile_quads = 32;
    return c;
  }
};

HillsScene& Hills() {
  static HillsScene* scene = new HillsScene();  // shared by the tests of this file
  return *scene;
}

TEST(GlRenderer, CreatesHeadlessOpenGl45Context) {
  const std::string d = DescribeEglContext();
  EXPECT_NE(d.find("OpenGL 4.5"), std::string::npos) << d;
  EXPECT_TRUE(HasEglRenderer());
}

TEST(GlRenderer, DeviceOnlyPlatformFailsWithOneClearErrorOrWorks) {
  // On a CPU-only machine the device platform has only Mesa's software device,
  // which is tried last; asking for "device" must either work or name what it tried.
  try {
    const std::string d = DescribeEglContext(EglPlatform::kDevice);
    EXPECT_NE(d.find("EGL device"), std::string::npos) << d;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tried:"), std::string::npos) << e.what();
  }
}

TEST(GlRenderer, DepthMatchesRayCastWithinHalfPercent) {
  HillsScene& s = Hills();
  const RenderView view = MakeView({20.0, -180.0, 380.0}, 25.0, 5.0, 96, 80, 40.0);
  RenderLighting light;
  light.to_sun_M = SunInM(120.0, 30.0);
  light.shadows = false;
  const RenderedImage gl = s.gl->Render(view, light);
  RayCastRenderer ref(s.marcher, Site());
  const RenderedImage rc = ref.Render(view, light);
  int compared = 0, mismatched_valid = 0;
  double worst = 0.0;
  for (size_t i = 0; i < gl.depth_m.size(); ++i) {
    const bool a = std::isfinite(gl.depth_m[i]), b = std::isfinite(rc.depth_m[i]);
    if (a != b) ++mismatched_valid;
    if (!a || !b) continue;
    ++compared;
    worst = std::max(worst, std::abs(double{gl.depth_m[i]} - rc.depth_m[i]) / rc.depth_m[i]);
  }
  EXPECT_EQ(compared, view.width * view.height);  // the view is all terrain
  EXPECT_EQ(mismatched_valid, 0);
  RecordProperty("worst_depth_rel", std::to_string(worst));
  EXPECT_LT(worst, kDepthRelTol);
  EXPECT_LT(worst, 1e-3);  // in practice much better than the requirement
}

TEST(GlRenderer, IntensityMatchesRayCastShadingWithinTwoPercentRms) {
  HillsScene& s = Hills();
  const RenderView view = MakeView({-30.0, -60.0, 300.0}, 10.0, 0.0, 96, 96, 45.0);
  RenderLighting light;
  light.to_sun_M = SunInM(250.0, 20.0);
  const RenderedImage gl = s.gl->Render(view, light);
  RayCastRenderer ref(s.marcher, Site());
  const RenderedImage rc = ref.Render(view, light);
  double sum2 = 0.0;
  int lit = 0, shadow_disagree = 0;
  for (size_t i = 0; i < gl.radiance.size(); ++i) {
    if (!std::isfinite(gl.depth_m[i]) || !std::isfinite(rc.depth_m[i])) continue;
    const bool lit_gl = gl.visibility[i] > 0.5f, lit_rc = rc.visibility[i] > 0.5f;
    if (lit_gl != lit_rc) ++shadow_disagree;
    if (!lit_gl || !lit_rc) continue;
    const double e = (gl.radiance[i] - rc.radiance[i]) / rc.radiance[i];
    sum2 += e * e;
    ++lit;
  }
  ASSERT_GT(lit, view.width * view.height / 2);
  const double rms = std::sqrt(sum2 / lit);
  RecordProperty("intensity_rms_rel", std::to_string(rms));
  EXPECT_LT(rms, kIntensityRmsTol);
  // Shadow-map and shadow-ray masks differ only along shadow edges.
  EXPECT_LT(shadow_disagree, view.width * view.height / 50);
}

TEST(GlRenderer, CraterShadowEdgeMatchesAnalyticWithinOnePixel) {
  // Paraboloid bowl h = d (r^2/R^2 - 1), sun in the west at elevation el: a
  // point is lit iff (x + R^2 tan(el)/d)^2 + y^2 >= R^2 (the shadow boundary is
  // the rim circle shifted by R^2 tan(el)/d down-sun).
  constexpr double R = 100.0, d = 20.0, el_deg = 10.0;
  LocalFunctionTerrain crater(
      Site(), [](double x, double y) { return testing::ParaboloidCrater(x, y, R, d); }, 300.0, 0.5,
      "paraboloid crater");
  TerrainMeshConfig mc;
  mc.half_width_m = 160.0;
  mc.finest_spacing_m = 1.0;
  mc.tile_quads = 32;
  const TerrainMesh mesh = TerrainMesh::Build(crater, Site(), mc);
  GlRendererConfig gc;
  gc.shadow_map_size = 2048;
  auto gl = MakeGlRenderer(mesh, nullptr, gc);
  constexpr double H = 300.0;
  const RenderView view = MakeView({0.0, 0.0, H}, 0.0, 0.0, 201, 201, 45.0);
  RenderLighting light;
  light.to_sun_M = SunInM(270.0, el_deg);
  const RenderedImage img = gl->Render(view, light);
  const double shift = R * R * std::tan(el_deg * kDegToRad) / d;
  int rows_checked = 0;
  double worst = 0.0;
  for (int v = 60; v <= 140; v += 10) {
    // Row v sees north = -(v - cy) * z / fy; iterate for the edge's depth.
    double y = 0.0, x_e = 0.0, z = H;
    for (int it = 0; it < 5; ++it) {
      y = -(v - view.cy) * z / view.fy;
      x_e = -shift + std::sqrt(R * R - y * y);
      z = H - testing::ParaboloidCrater(x_e, y, R, d);
    }
    const double u_expected = view.cx + view.fx * x_e / z;
    // First crossing of visibility 0.5, scanning east from the crater centre.
    double u_found = std::nan("");
    // Start just inside the west (sun-side) rim, which is in shadow.
    const double x_rim = -std::sqrt(R * R - y * y) + 3.0;
    const int u0 = static_cast<int>(view.cx + view.fx * x_rim / (H + d));
    ASSERT_LT(img.visibility[static_cast<size_t>(v) * view.width + u0], 0.5f) << "row " << v;
    for (int u = u0; u + 1 < view.width; ++u) {
      const float a = img.visibility[static_cast<size_t>(v) * view.width + u];
      const float b = img.visibility[static_cast<size_t>(v) * view.width + u + 1];
      if (a < 0.5f && b >= 0.5f) {
        u_found = u + (0.5 - a) / (b - a);
        break;
      }
    }
    ASSERT_TRUE(std::isfinite(u_found)) << "no shadow edge on row " << v;
    worst = std::max(worst, std::abs(u_found - u_expected));
    ++rows_checked;
  }
  EXPECT_EQ(rows_checked, 9);
  RecordProperty("worst_shadow_edge_px", std::to_string(worst));
  EXPECT_LT(worst, kShadowEdgeTolPx);
}

TEST(GlRenderer, PhotometryGpuMatchesCpu) {
  HillsScene& s = Hills();
  std::vector<Eigen::Vector3d> in;
  for (double i_deg = 0; i_deg <= 88; i_deg += 8) {
    for (double e_deg = 0; e_deg <= 88; e_deg += 8) {
      for (double t : {0.0, 0.5, 1.0}) {
        // A phase angle between |i - e| and i + e.
        const double g = std::abs(i_deg - e_deg) +
                         t * (std::min(i_deg + e_deg, 180.0) - std::abs(i_deg - e_deg));
        in.emplace_back(std::cos(i_deg * kDegToRad), std::cos(e_deg * kDegToRad),
                        std::cos(g * kDegToRad));
      }
    }
  }
  for (PhotometricModel m : {PhotometricModel::kLambert, PhotometricModel::kLommelSeeliger,
                             PhotometricModel::kLunarLambert, PhotometricModel::kHapke}) {
    PhotometryConfig c;
    c.model = m;
    const std::vector<double> gpu = s.gl->CalcReflectanceOnGpu(c, in);
    ASSERT_EQ(gpu.size(), in.size());
    double worst = 0.0;
    for (size_t k = 0; k < in.size(); ++k) {
      // The GPU sees float inputs; so does the reference.
      const Eigen::Vector3d f = in[k].cast<float>().cast<double>();
      const double cpu = CalcReflectance(c, f.x(), f.y(), std::acos(f.z()));
      const double err = std::abs(gpu[k] - cpu) / std::max(std::abs(cpu), 1e-3);
      if (err > worst && std::getenv("TRNSIM_DEBUG_PROBE")) {
        std::printf("%s mu0 %g mu %g cosg %g cpu %g gpu %g\n", PhotometricModelToString(m).c_str(),
                    f.x(), f.y(), f.z(), cpu, gpu[k]);
      }
      worst = std::max(worst, err);
    }
    // float GLSL (llvmpipe's acos/pow/tan) against double C++.
    EXPECT_LT(worst, 5e-4) << PhotometricModelToString(m);
  }
}

TEST(GlRenderer, IdenticalFramesForIdenticalInputs) {
  HillsScene& s = Hills();
  const RenderView view = MakeView({0.0, 0.0, 250.0}, 0.0, 0.0, 64, 64, 40.0);
  RenderLighting light;
  light.to_sun_M = SunInM(90.0, 15.0);
  const RenderedImage a = s.gl->Render(view, light);
  const RenderedImage b = s.gl->Render(view, light);
  EXPECT_EQ(a.radiance, b.radiance);
  EXPECT_EQ(a.visibility, b.visibility);
  EXPECT_GT(a.CountLit(), 0);
}

TEST(GlRenderer, NoCracksBetweenLevelsOfDetail) {
  HillsScene& s = Hills();
  // Oblique view: near tiles at level 0, far tiles coarser.
  const RenderView view = MakeView({0.0, -300.0, 120.0}, 60.0, 0.0, 128, 96, 50.0);
  RenderLighting light;
  light.to_sun_M = SunInM(90.0, 40.0);
  const RenderedImage img = s.gl->Render(view, light);
  int cracks = 0, valid = 0;
  for (int v = 1; v + 1 < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      auto ok = [&](int vv) {
        return std::isfinite(img.depth_m[static_cast<size_t>(vv) * img.width + u]);
      };
      valid += ok(v);
      if (!ok(v) && ok(v - 1) && ok(v + 1)) ++cracks;
    }
  }
  EXPECT_GT(valid, img.width * img.height / 3);
  EXPECT_EQ(cracks, 0);
}

TEST(GlRenderer, FarFramesUseCoarserLevels) {
  HillsScene& s = Hills();
  RenderLighting light;
  light.to_sun_M = SunInM(90.0, 40.0);
  // SmoothHills lies at 100 +- 16 m.
  s.gl->Render(MakeView({0.0, 0.0, 170.0}, 0.0, 0.0, 64, 64, 40.0), light);
  const int64_t near_tris = s.gl->last_stats().triangles;
  s.gl->Render(MakeView({0.0, 0.0, 15000.0}, 0.0, 0.0, 64, 64, 40.0), light);
  const int64_t far_tris = s.gl->last_stats().triangles;
  const int far_tiles = s.gl->last_stats().tiles_drawn;
  EXPECT_GT(far_tiles, 0);
  // From 15 km every tile is at its coarsest level (2 x 2 quads + skirts).
  EXPECT_EQ(far_tris, far_tiles * (2 * 2 * 2 + 4 * 2 * 2));
  EXPECT_GT(near_tris, 0);
}

TEST(GlRenderer, RejectsMeshOverGpuMemoryBudget) {
  HillsScene& s = Hills();
  GlRendererConfig c;
  c.gpu_memory_budget_mb = 1.0;
  try {
    (void)MakeGlRenderer(s.mesh, nullptr, c);
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "gpu_memory_budget_mb");  // re-thrown at the camera file's line by callers
  }
  // The mesh budget counts the tiles inside the terrain (the mesh is clipped to it).
  TerrainMeshConfig mc;
  mc.half_width_m = 300.0;
  mc.finest_spacing_m = 1.0;
  mc.gpu_memory_budget_mb = 1.0;
  try {
    TerrainMesh::Build(s.terrain, Site(), mc);
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("GPU memory budget"), std::string::npos) << e.what();
  }
}

TEST(GlRenderer, AlbedoMapModulatesRadiance) {
  HillsScene& s = Hills();
  AlbedoMap map;
  map.east0_m = -400;
  map.north0_m = -400;
  map.spacing_m = 10;
  map.cols = map.rows = 81;
  map.values.resize(81 * 81);
  for (int j = 0; j < 81; ++j) {
    for (int i = 0; i < 81; ++i) map.values[j * 81 + i] = i < 40 ? 0.05f : 0.20f;  // west dark
  }
  auto gl = MakeGlRenderer(s.mesh, &map);
  const RenderView view = MakeView({0.0, 0.0, 200.0}, 0.0, 0.0, 64, 64, 40.0);
  RenderLighting light;
  light.to_sun_M = SunInM(0.0, 60.0);
  light.shadows = false;
  const RenderedImage a = gl->Render(view, light);
  RayCastRenderer ref(s.marcher, Site(), &map);
  const RenderedImage b = ref.Render(view, light);
  // West (left) half darker than east, and both renderers agree.
  double west = 0, east = 0, sum2 = 0;
  int n = 0;
  for (int v = 0; v < 64; ++v) {
    for (int u = 0; u < 64; ++u) {
      const size_t i = static_cast<size_t>(v) * 64 + u;
      if (u < 20) west += a.radiance[i];
      if (u > 44) east += a.radiance[i];
      if (std::abs(u - 31.5) > 3) {
        const double e = (a.radiance[i] - b.radiance[i]) / b.radiance[i];
        sum2 += e * e;
        ++n;
      }
    }
  }
  EXPECT_GT(east, 3.0 * west);
  EXPECT_LT(std::sqrt(sum2 / n), kIntensityRmsTol);
}

}  // namespace
}  // namespace trnsim

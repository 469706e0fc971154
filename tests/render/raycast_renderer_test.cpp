// The ray-cast camera renderer on the Embree scene: the same image as the EGL
// renderer (run for real on Mesa llvmpipe through EGL surfaceless on CPU-only
// machines, not skipped), deterministic whatever the thread count, and its
// sub-pixel anti-aliasing.

#include "render/raycast_renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/errors.h"
#include "core/frames.h"
#include "env/procedural.h"
#include "render/embree_scene.h"
#include "render/gl_renderer.h"
#include "render/terrain_mesh.h"
#include "tests/render/camera_test_terrains.h"

namespace trnsim {
namespace {

// The agreement between the two backends.
constexpr double kIntensityRmsTol = 0.02;     // lit-pixel I/F, RMS relative
constexpr double kDepthRelTol = 1e-3;         // every pixel both see
constexpr double kShadowAgreementMin = 0.98;  // pixels away from shadow edges

const LandingFrame& Site() {
  static const LandingFrame L(-8.0 * kDegToRad, 12.0 * kDegToRad);
  return L;
}

Eigen::Vector3d SunInM(double az_deg, double el_deg) {
  const double az = az_deg * kDegToRad, el = el_deg * kDegToRad;
  return Site().R_ML() *
         Eigen::Vector3d(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
}

RenderView MakeView(const Eigen::Vector3d& p_LC_L, double roll_deg, int w, int h, double hfov_deg) {
  RenderView v;
  v.X_MC = Site().X_ML() * MakeViewPoseInL(p_LC_L, roll_deg * kDegToRad, 0.0, 0.0);
  v.width = w;
  v.height = h;
  v.fx = v.fy = 0.5 * w / std::tan(0.5 * hfov_deg * kDegToRad);
  v.cx = 0.5 * (w - 1);
  v.cy = 0.5 * (h - 1);
  v.near_m = 1.0;
  return v;
}

// A rough procedural site: 600 m square at 1 m posts, craters up to 60 m,
// rocks, 1 m RMS roughness at 50 m.
ProceduralTerrainConfig RoughSite() {
  ProceduralTerrainConfig c;
  c.site_lat_rad = Site().lat_rad();
  c.site_lon_rad = Site().lon_rad();
  c.size_east_m = c.size_north_m = 600.0;
  c.resolution_m = 1.0;
  c.seed = 42;
  c.craters.d_max_m = 60.0;
  c.roughness.rms_m = 1.0;
  c.roughness.reference_scale_m = 50.0;
  return c;
}

struct RoughScene {
  std::unique_ptr<RasterTerrain> terrain = MakeProceduralTerrainSource(RoughSite());
  EmbreeScene scene{*terrain, PlanSceneLayers(*terrain, Site(), {})};
};

RoughScene& Rough() {
  static RoughScene* s = new RoughScene();  // shared by the tests of this file
  return *s;
}

// The EGL renderer of the same site, for the one test that compares with it
// (its 0.5 m mesh is most of this file's set-up time).
std::unique_ptr<GlRenderer> MakeRoughGl() {
  // Mesh posts at half the raster's: the mesh follows the raster's bilinear
  // surface, and its vertex normals (central differences over one raster
  // post) are the field the Embree scene interpolates.
  TerrainMeshConfig mc;
  mc.half_width_m = 280.0;
  mc.finest_spacing_m = 0.5;
  mc.tile_quads = 64;
  GlRendererConfig gc;
  gc.lod_pixels = 0.7;
  return MakeGlRenderer(TerrainMesh::Build(*Rough().terrain, Site(), mc), nullptr, gc);
}

RayCastRenderer MakeRayCast(int threads, int samples_per_pixel = 1, int tile_px = 32) {
  RayCastRendererConfig c;
  c.threads = threads;
  c.samples_per_pixel = samples_per_pixel;
  c.tile_px = tile_px;
  return RayCastRenderer(Rough().scene, Site(), nullptr, c);
}

bool Lit(const RenderedImage& img, size_t i) {
  return std::isfinite(img.depth_m[i]) && img.visibility[i] > 0.5f;
}

TEST(RayCastRenderer, MatchesTheEglRendererOnARoughSiteAtLowSun) {
  const std::unique_ptr<GlRenderer> gl_renderer = MakeRoughGl();
  const RenderView view = MakeView({-20.0, 10.0, 120.0}, 12.0, 128, 112, 45.0);
  RenderLighting light;
  light.to_sun_M = SunInM(250.0, 12.0);
  const RenderedImage gl = gl_renderer->Render(view, light);
  const RenderedImage rc = MakeRayCast(2).Render(view, light);
  ASSERT_EQ(rc.depth_m.size(), gl.depth_m.size());

  int both = 0, valid_mismatch = 0, lit = 0, interior = 0, interior_agree = 0, shadowed = 0;
  double worst_depth = 0.0, sum2 = 0.0, sum_if = 0.0;
  for (int v = 0; v < view.height; ++v) {
    for (int u = 0; u < view.width; ++u) {
      const size_t i = static_cast<size_t>(v) * view.width + u;
      const bool a = std::isfinite(gl.depth_m[i]), b = std::isfinite(rc.depth_m[i]);
      if (a != b) ++valid_mismatch;
      if (!a || !b) continue;
      ++both;
      worst_depth =
          std::max(worst_depth, std::abs(double{gl.depth_m[i]} - rc.depth_m[i]) / rc.depth_m[i]);
      shadowed += Lit(rc, i) ? 0 : 1;
      // Lit: fully lit in both (the shadow map's PCF penumbra at shadow edges
      // is compared by the mask below).
      if (Lit(rc, i) && gl.visibility[i] == 1.0f) {
        const double e = gl.radiance[i] - rc.radiance[i];
        sum2 += e * e;
        sum_if += rc.radiance[i];
        ++lit;
      }
      // Away from edges: the ray-cast mask is the same over the 3 x 3 neighbourhood.
      if (u == 0 || v == 0 || u + 1 == view.width || v + 1 == view.height) continue;
      bool uniform = true;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          uniform = uniform && Lit(rc, i + dv * view.width + du) == Lit(rc, i);
        }
      }
      if (!uniform) continue;
      ++interior;
      interior_agree += Lit(gl, i) == Lit(rc, i) ? 1 : 0;
    }
  }
  EXPECT_EQ(both, view.width * view.height);  // the view is all terrain
  EXPECT_EQ(valid_mismatch, 0);
  // Low sun on rough terrain: a real shadow test, with enough lit pixels.
  EXPECT_GT(shadowed, both / 20);
  ASSERT_GT(lit, both / 2);
  // RMS of the I/F difference relative to the mean lit I/F (a per-pixel
  // relative error is ill-conditioned at the terminator, where I/F -> 0).
  const double rms = std::sqrt(sum2 / lit) / (sum_if / lit);
  const double agreement = static_cast<double>(interior_agree) / interior;
  RecordProperty("intensity_rms_rel", std::to_string(rms));
  RecordProperty("depth_max_rel", std::to_string(worst_depth));
  RecordProperty("shadow_agreement", std::to_string(agreement));
  EXPECT_LT(rms, kIntensityRmsTol);
  EXPECT_LT(worst_depth, kDepthRelTol);
  EXPECT_GT(interior, both / 2);
  EXPECT_GE(agreement, kShadowAgreementMin);
}

TEST(RayCastRenderer, ImageDoesNotDependOnTheThreadCount) {
  const RenderView view = MakeView({30.0, -40.0, 150.0}, -8.0, 75, 61, 50.0);
  RenderLighting light;
  light.to_sun_M = SunInM(100.0, 15.0);
  const RenderedImage one = MakeRayCast(1, 1, 8).Render(view, light);
  ASSERT_GT(one.CountLit(), 0);
  ASSERT_LT(one.CountLit(), one.CountValid());  // some shadow
  for (int threads : {2, 3, 7}) {
    const RenderedImage many = MakeRayCast(threads, 1, 8).Render(view, light);
    EXPECT_EQ(many.radiance, one.radiance) << threads;  // bit for bit
    EXPECT_EQ(many.visibility, one.visibility) << threads;
    EXPECT_EQ(many.depth_m, one.depth_m) << threads;
  }
  // The tile size only changes the work split, not the pixels.
  const RenderedImage big_tiles = MakeRayCast(2, 1, 64).Render(view, light);
  EXPECT_EQ(big_tiles.radiance, one.radiance);
  EXPECT_EQ(big_tiles.depth_m, one.depth_m);
}

TEST(RayCastRenderer, PacketsGiveTheOneRayAtATimeImage) {
  // The same renderer over a caster without packets (CastRay per ray, face
  // normals): depth and cast shadows must agree; shading normals differ from
  // face normals only slightly on smooth hills.
  class SingleRays final : public RayCaster {
   public:
    explicit SingleRays(const RayCaster& c) : c_(c) {}
    RayHit CastRay(const Ray& ray) const override { return c_.CastRay(ray); }

   private:
    const RayCaster& c_;
  };
  const testing::LocalFunctionTerrain hills(Site(), testing::SmoothHills, 400.0, 1.0, "hills");
  const EmbreeScene scene(hills, PlanSceneLayers(hills, Site(), {}));
  const SingleRays single(scene);
  const RenderView view = MakeView({40.0, -30.0, 250.0}, 0.0, 48, 40, 40.0);
  RenderLighting light;
  light.to_sun_M = SunInM(270.0, 8.0);
  RayCastRendererConfig c;
  c.threads = 2;
  const RenderedImage packets = RayCastRenderer(scene, Site(), nullptr, c).Render(view, light);
  const RenderedImage rays = RayCastRenderer(single, Site(), nullptr, c).Render(view, light);
  int depth_diff = 0, vis_diff = 0;
  double sum2 = 0.0, sum_if = 0.0;
  int lit = 0;
  for (size_t i = 0; i < packets.depth_m.size(); ++i) {
    depth_diff += std::abs(packets.depth_m[i] - rays.depth_m[i]) > 1e-4f * rays.depth_m[i] ? 1 : 0;
    vis_diff += packets.visibility[i] != rays.visibility[i] ? 1 : 0;
    if (packets.visibility[i] > 0.5f && rays.visibility[i] > 0.5f) {
      sum2 += std::pow(packets.radiance[i] - rays.radiance[i], 2);
      sum_if += rays.radiance[i];
      ++lit;
    }
  }
  EXPECT_EQ(depth_diff, 0);
  EXPECT_LE(vis_diff, static_cast<int>(packets.depth_m.size() / 200));
  EXPECT_GT(packets.CountLit(), packets.CountValid() / 2);
  EXPECT_LT(packets.CountLit(), packets.CountValid());  // the crater casts a shadow
  ASSERT_GT(lit, 0);
  EXPECT_LT(std::sqrt(sum2 / lit) / (sum_if / lit), 0.02);
}

TEST(RayCastRenderer, SubPixelSamplesAverageRadianceAndKeepTheCentreDepth) {
  const RenderView view = MakeView({-10.0, 20.0, 110.0}, 0.0, 64, 64, 40.0);
  RenderLighting light;
  light.to_sun_M = SunInM(270.0, 10.0);
  const RenderedImage one = MakeRayCast(2, 1).Render(view, light);
  double mean1 = 0.0;
  for (float r : one.radiance) mean1 += r;
  mean1 /= one.radiance.size();
  for (int spp : {4, 9, 16}) {
    const RenderedImage aa = MakeRayCast(2, spp).Render(view, light);
    EXPECT_EQ(aa.depth_m, one.depth_m) << spp;  // depth from the centre ray
    double mean = 0.0;
    int partial = 0;
    for (size_t i = 0; i < aa.radiance.size(); ++i) {
      mean += aa.radiance[i];
      partial += (aa.visibility[i] > 0.01f && aa.visibility[i] < 0.99f) ? 1 : 0;
    }
    mean /= aa.radiance.size();
    // Shadow edges become partial visibility; the mean I/F is unbiased.
    EXPECT_GT(partial, 0) << spp;
    EXPECT_NEAR(mean / mean1, 1.0, 0.02) << spp;
  }
}

TEST(RayCastRenderer, BadConfigIsAConfigErrorNamingTheKey) {
  RayCastRendererConfig c;
  c.samples_per_pixel = 3;
  try {
    c.Validate();
    FAIL() << "samples_per_pixel 3 accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "raycast.samples_per_pixel");
  }
  c.samples_per_pixel = 4;
  c.tile_px = 30;
  EXPECT_THROW(c.Validate(), ConfigError);
  c.tile_px = 16;
  c.threads = -1;
  EXPECT_THROW(c.Validate(), ConfigError);
  c.threads = 1;
  EXPECT_NO_THROW(c.Validate());
  const testing::LocalFunctionTerrain hills(Site(), testing::SmoothHills, 100.0, 2.0, "hills");
  const EmbreeScene scene(hills, PlanSceneLayers(hills, Site(), {}));
  EXPECT_THROW(RayCastRenderer(scene, Site(), nullptr, RayCastRendererConfig{0, 2}), ConfigError);
}

}  // namespace
}  // namespace trnsim

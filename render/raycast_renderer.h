#pragma once
// Ray-cast camera renderer: primary rays through the pixels and shadow rays
// toward the sun through any RayCaster (the run's Embree scene, or the
// ray-march reference in tests), shaded by the same render/photometry
// functions the EGL renderer's GLSL mirrors. It is the fast path on a
// CPU-only machine (Embree packets outrun llvmpipe, docs/performance.md) and
// the reference the EGL renderer is tested against. It uses no GL: it is
// available in a build without EGL.
//
// Work: the image is cut into tiles of tile_px x tile_px pixels, handed to
// `threads` workers from a shared counter. Inside a tile the primary rays go
// to RayCaster::CastRayBatch in runs of 16 covering 4 x 4 pixel blocks (one
// Embree packet each), then the shadow rays of the lit samples, in the same
// order, to RayCaster::CalcOccludedBatch. Every pixel is computed by one
// worker from its own rays only, so the image is bit-identical whatever the
// number of threads.
//
// Anti-aliasing: samples_per_pixel = k^2 (1, 4, 9 or 16) rays per pixel on a
// stratified k x k grid at sub-pixel offsets ((i + 0.5) / k - 0.5); radiance
// and sun visibility are the means over the k^2 samples (a sample that sees no
// terrain adds 0). Depth (and whether the pixel sees terrain) always comes from
// the ray through the pixel centre (one more primary ray when k is even), so
// the depth map does not depend on samples_per_pixel.
//
// Conventions: render/scene_renderer.h. Shading uses the hit's
// shading_normal_M (the posts' normals interpolated, as the EGL renderer
// interpolates its vertex normals) where the caster gives one, else its
// normal_M; the albedo is the AlbedoMap at the hit's (east, north) in L when a
// map is given, else the hit's albedo when the caster has one, else the
// photometry's constant. A shadow ray starts max(shadow_offset_min_m,
// shadow_offset_rel * range) above the hit along its geometric normal.

#include <memory>
#include <string>

#include "env/moon.h"
#include "render/photometry.h"
#include "render/ray_caster.h"
#include "render/scene_renderer.h"

namespace trnsim {

struct RayCastRendererConfig {
  /// Worker threads (tiles are shared among them); 0 = hardware concurrency.
  int threads = 0;
  /// Rays per pixel for radiance and visibility: 1, 4, 9 or 16 (k x k grid).
  int samples_per_pixel = 1;
  /// Tile edge [pixels], a multiple of 4 in [4, 1024].
  int tile_px = 32;
  /// Shadow-ray start offset along the normal: max(min_m, rel * range).
  double shadow_offset_min_m = 0.02;
  double shadow_offset_rel = 1e-5;
  /// Throws ConfigError naming the key (raycast.threads, raycast.samples_per_pixel...).
  void Validate() const;
};

class RayCastRenderer final : public SceneRenderer {
 public:
  /// `caster` and `albedo` (may be null) must outlive the renderer.
  RayCastRenderer(const RayCaster& caster, const LandingFrame& L, const AlbedoMap* albedo = nullptr,
                  RayCastRendererConfig config = {});
  RenderedImage Render(const RenderView& view, const RenderLighting& lighting) override;
  /// "ray cast (CPU, T threads, S samples/pixel)".
  std::string description() const override;
  const RayCastRendererConfig& config() const { return config_; }
  /// Worker threads a Render() uses (config threads, or the hardware's).
  int threads() const;

 private:
  const RayCaster& caster_;
  LandingFrame frame_;
  const AlbedoMap* albedo_;
  RayCastRendererConfig config_;
};

}  // namespace trnsim

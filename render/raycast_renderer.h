#pragma once
// Ray-cast reference renderer: one primary ray per pixel centre through any
// RayCaster (the Embree scene or the ray-march reference), shading from the
// same render/photometry functions the GLSL mirrors, and one shadow ray per
// lit pixel toward the sun (a ray-cast shadow mask). It is the reference the
// EGL renderer is tested against, and a backend of its own: on a CPU-only
// machine with Embree it can outrun llvmpipe (REFERENCE.md).
//
// Conventions: render/scene_renderer.h. The surface normal is the hit's
// normal_M; the albedo is the AlbedoMap at the hit's (east, north) in L when a
// map is given, else the hit's albedo when the caster has one, else the
// photometry's constant.

#include <memory>
#include <string>

#include "env/moon.h"
#include "render/photometry.h"
#include "render/ray_caster.h"
#include "render/scene_renderer.h"

namespace trnsim {

struct RayCastRendererConfig {
  /// Worker threads (rows are split among them); 0 = hardware concurrency.
  int threads = 0;
  /// Shadow-ray start offset along the normal: max(min_m, rel * range).
  double shadow_offset_min_m = 0.02;
  double shadow_offset_rel = 1e-5;
};

class RayCastRenderer final : public SceneRenderer {
 public:
  /// `caster` and `albedo` (may be null) must outlive the renderer.
  RayCastRenderer(const RayCaster& caster, const LandingFrame& L, const AlbedoMap* albedo = nullptr,
                  RayCastRendererConfig config = {});
  RenderedImage Render(const RenderView& view, const RenderLighting& lighting) override;
  std::string description() const override { return "ray-cast reference"; }

 private:
  const RayCaster& caster_;
  LandingFrame frame_;
  const AlbedoMap* albedo_;
  RayCastRendererConfig config_;
};

}  // namespace trnsim

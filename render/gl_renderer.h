#pragma once
// Headless EGL/OpenGL 4.5 core renderer of a TerrainMesh (no X, no Wayland).
//
// Context: MakeGlRenderer() tries, in order (GlRendererConfig::platform):
//   1. the EGL device platform (EGL_EXT_device_enumeration + EGL_EXT_platform_device)
//      on hardware devices, e.g. an NVIDIA GPU without a display;
//   2. Mesa's surfaceless platform (EGL_MESA_platform_surfaceless), which on a
//      CPU-only machine is llvmpipe;
//   3. the EGL device platform on a software device (EGL_MESA_device_software).
// Each needs an OpenGL 4.5 core context made current without a surface
// (EGL_KHR_surfaceless_context); rendering goes to an offscreen framebuffer.
// When nothing works it throws one std::runtime_error naming every attempt and
// why it failed. The process's malloc is tuned once (mallopt M_TRIM_THRESHOLD
// and M_MMAP_THRESHOLD, see REFERENCE.md) so that llvmpipe does not return and
// re-fault its memory every frame.
//
// Frame: the mesh is uploaded once at construction (one vertex buffer, one
// shared index buffer per level size); each Render() selects a level per tile
// (TerrainMesh::SelectLevel), culls tiles outside the view frustum, draws a
// sun shadow map (orthographic along the sun direction, fitted to the visible
// tiles' footprint in the light's view, shadow_map_size^2 texels, hardware 2x2 PCF) and then the
// camera pass, which writes I/F (photometry from PhotometryGlsl()), sun visibility and the depth
// along the optical axis into an RGBA32F target that is read back. Precision: tile origins relative
// to the camera (and to the light frame) are formed in double on the CPU; the depth buffer is float
// with reversed Z and an infinite far plane (glClipControl zero-to-one).
//
// The EGL and GL headers stay in gl_renderer.cpp; this header exposes only
// Eigen, std and trnsim types.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "render/photometry.h"
#include "render/scene_renderer.h"
#include "render/terrain_mesh.h"

namespace trnsim {

/// Whether this build has the EGL/OpenGL renderer (TRNSIM_WITH_EGL and EGL
/// found at configure time). A function, not a macro of this header: only
/// gl_renderer.cpp is compiled differently without EGL, so that every other
/// object of the two builds is the same (and ccache shares them).
bool HasEglRenderer();

enum class EglPlatform { kAuto, kDevice, kSurfaceless };
std::string EglPlatformToString(EglPlatform platform);
/// "auto", "device", "surfaceless"; throws ConfigError (key "gl.platform").
EglPlatform StringToEglPlatform(std::string_view name);

struct GlRendererConfig {
  EglPlatform platform = EglPlatform::kAuto;
  /// Shadow map edge [texels].
  int shadow_map_size = 2048;
  /// Largest projected post spacing [px] before a coarser level is used.
  double lod_pixels = 1.5;
  /// GPU memory the renderer may use (mesh, targets, shadow map, albedo) [MiB].
  double gpu_memory_budget_mb = 1024.0;
  /// Throws ConfigError naming the YAML key (no file or line: see core/errors.h).
  void Validate() const;
};

class GlRenderer : public SceneRenderer {
 public:
  struct FrameStats {
    int tiles_drawn = 0;           ///< camera pass
    int64_t triangles = 0;         ///< camera pass
    int shadow_tiles_drawn = 0;    ///< shadow pass
    int64_t shadow_triangles = 0;  ///< shadow pass
    double shadow_texel_m = 0.0;   ///< shadow map texel size
  };
  /// Statistics of the last Render() or DrawBare().
  virtual const FrameStats& last_stats() const = 0;

  /// Evaluates the GLSL trnsimReflectance() on the GPU for each (mu0, mu,
  /// cos g) and returns R (un-normalized), for the test that the GLSL mirror
  /// of render/photometry agrees with the C++.
  virtual std::vector<double> CalcReflectanceOnGpu(
      const PhotometryConfig& config, const std::vector<Eigen::Vector3d>& mu0_mu_cosg) = 0;

  /// A bare draw of the same mesh with the same level selection and culling:
  /// trivial shaders, an optional depth-only sun pass of the same size, and the
  /// same read-back; for the benchmark's overhead ratio. Returns the number of
  /// covered pixels.
  virtual int DrawBare(const RenderView& view, const Eigen::Vector3d& to_sun_M,
                       bool shadow_pass) = 0;
};

/// The EGL renderer of `mesh` (uploaded now; the mesh may be destroyed after).
/// `albedo` may be null (the photometry's constant albedo applies). Throws
/// std::runtime_error naming every EGL platform tried when none gives an
/// OpenGL 4.5 core context, or "built without EGL" when !HasEglRenderer();
/// DataError when the mesh and targets exceed gpu_memory_budget_mb.
std::unique_ptr<GlRenderer> MakeGlRenderer(const TerrainMesh& mesh, const AlbedoMap* albedo,
                                           const GlRendererConfig& config = {});

/// Creates a context only and describes it ("EGL surfaceless: llvmpipe ...,
/// OpenGL 4.5 (Core Profile) Mesa 22.3.6"); throws like MakeGlRenderer().
std::string DescribeEglContext(EglPlatform platform = EglPlatform::kAuto);

/// Sets malloc tunables for llvmpipe (idempotent; done by MakeGlRenderer()).
void TuneMallocForSoftwareRendering();

}  // namespace trnsim

#pragma once
// The camera sensor: pinhole intrinsics with Brown-Conrady distortion, a
// rendered ideal frame (render/scene_renderer.h: EGL or ray cast), point-spread
// blur, exposure from radiance factor I/F to electrons, shot, dark and read
// noise (seeded streams, core/rng.h), quantization to 8, 12 or 16 bits, a
// depth map (float32 metres along the optical axis) and a JSON sidecar per
// frame (pose X_MC, intrinsics, sun, time).
//
// Camera frame C: x right, y down (image rows), z along the optical axis
// (OpenCV). Pixel (u, v): column u, row v, pixel centres at integers.
// Distortion (Brown-Conrady) maps ideal normalized coordinates (x, y) = (X/Z,
// Y/Z) to distorted ones:
//   r^2 = x^2 + y^2, radial = 1 + k1 r^2 + k2 r^4 + k3 r^6,
//   x_d = x radial + 2 p1 x y + p2 (r^2 + 2 x^2),
//   y_d = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y,
//   u = fx x_d + cx, v = fy y_d + cy.
// Renderer: `egl` rasterizes a TerrainMesh with OpenGL (render/gl_renderer.h),
// `raycast` casts packets of rays through a RayCaster, in practice the run's
// Embree scene (render/raycast_renderer.h); `auto` takes raycast when EGL
// renders in software (Mesa llvmpipe or softpipe) or is absent, and EGL on a
// hardware device. Both give the ideal frame below; the camera chain after it
// (distortion, PSF, exposure, noise, quantization) is the same.
// A distorted frame is resampled from an ideal render that covers the whole
// distorted field (radiance bilinear, depth from the nearest ideal pixel).
//
// Exposure: electrons e = Poisson(I/F * signal_e_per_s_at_unit_if * t_exp +
// dark_current_e_per_s * t_exp) + Normal(0, read_noise_e); DN = round(e /
// gain + black_level_dn) clamped to [0, 2^bits - 1], gain = full_well_e /
// (2^bits - 1) electrons per DN.
//
// YAML (data/sensors/nav_camera.yaml; every key optional, unknown keys fail):
//   name, rate_hz, width, height, fov_deg (horizontal) or fx, fy, cx, cy,
//   distortion {k1, k2, k3, p1, p2}, bits, exposure {time_s,
//   signal_e_per_s_at_unit_if, full_well_e, read_noise_e, dark_current_e_per_s,
//   black_level_dn}, psf_sigma_px, noise, near_m, shadows, renderer (egl |
//   raycast | auto), raycast {samples_per_pixel (1, 4, 9, 16), threads},
//   photometry {model, albedo, ambient, hapke {w, b0, h, b}},
//   mesh {half_width_m, finest_spacing_m, tile_quads, detail_radius_m},
//   gl {platform, shadow_map_size, lod_pixels}, gpu_memory_budget_mb,
//   mounting {position_m, rpy_deg}.

#include <Eigen/Core>

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "core/frames.h"
#include "core/rng.h"
#include "core/sim_time.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "render/gl_renderer.h"
#include "render/image_io.h"
#include "render/photometry.h"
#include "render/ray_caster.h"
#include "render/raycast_renderer.h"
#include "render/scene_renderer.h"
#include "render/terrain_mesh.h"

namespace trnsim {

struct BrownConrady {
  double k1 = 0.0;
  double k2 = 0.0;
  double k3 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  bool is_zero() const { return k1 == 0 && k2 == 0 && k3 == 0 && p1 == 0 && p2 == 0; }
  /// Ideal normalized -> distorted normalized coordinates.
  Eigen::Vector2d Distort(const Eigen::Vector2d& x) const;
  /// Inverse of Distort (Newton with the analytic Jacobian, from x_d);
  /// converges for the moderate distortions of navigation cameras.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& x_d) const;
};

struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  BrownConrady distortion;
  /// Pixel of a point in C (z > 0), with distortion.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_C) const;
};

enum class CameraBackend { kEgl, kRayCast, kAuto };
std::string CameraBackendToString(CameraBackend backend);
/// "egl", "raycast" or "auto"; throws ConfigError (key "renderer") otherwise.
CameraBackend StringToCameraBackend(std::string_view name);

struct CameraExposureConfig {
  double time_s = 0.004;
  /// Electrons per second collected per pixel at I/F = 1.
  double signal_e_per_s_at_unit_if = 1.6667e7;
  double full_well_e = 20000.0;
  double read_noise_e = 8.0;
  double dark_current_e_per_s = 20.0;
  double black_level_dn = 16.0;
};

/// Mounting of C on the body B: mounting {position_m: [x, y, z] (p_BC_B),
/// rpy_deg: [roll, pitch, yaw]} with R_BC = Rz(yaw) Ry(pitch) Rx(roll) (the
/// same keys as the LIDAR mountings).
struct CameraMounting {
  Eigen::Vector3d p_BC_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();
  Pose X_BC() const;
};

struct CameraConfig {
  std::string name = "nav_camera";
  double rate_hz = 1.0;
  int width = 512;
  int height = 512;
  /// Horizontal field of view; used when fx is not given (fx = fy, centred).
  double fov_rad = 30.0 * kDegToRad;
  /// Explicit intrinsics (all four, or none).
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  BrownConrady distortion;
  int bits = 12;
  CameraExposureConfig exposure;
  double psf_sigma_px = 0.5;
  bool noise = true;
  double near_m = 0.5;
  bool shadows = true;
  CameraBackend backend = CameraBackend::kEgl;
  RayCastRendererConfig raycast;  ///< used by the raycast backend
  PhotometryConfig photometry;
  TerrainMeshConfig mesh;
  GlRendererConfig gl;
  CameraMounting mounting;  ///< X_BC: the camera frame C on the body B
};

/// Reads a camera mapping (see the top); Finish()es every mapping so unknown
/// keys fail; ConfigError for bad values (zero field of view, bits not 8/12/16...).
CameraConfig LoadCameraConfig(const ConfigNode& node);
CameraConfig LoadCameraConfigFile(const std::filesystem::path& path);

CameraIntrinsics CalcIntrinsics(const CameraConfig& config);

/// One camera frame. `dn` and `depth_m` have the intrinsics' size; depth is NaN
/// where no terrain is seen. A frame that cannot be a result (no terrain in
/// view, no lit pixel while the sun is up, camera below the terrain) has
/// valid == false and says why in `flag`; its pixels are not to be used.
struct CameraFrame {
  SimTime t;
  Pose X_MC = Pose::Identity();
  Eigen::Vector3d to_sun_M = Eigen::Vector3d::UnitZ();
  double sun_elevation_rad = 0.0;  ///< at the camera's nadir point (local ENU)
  CameraIntrinsics intrinsics;
  int bits = 12;
  Image<uint16_t> dn;
  Image<float> depth_m;
  int valid_pixels = 0;
  int lit_pixels = 0;
  bool valid = true;
  std::string flag;
  std::string renderer;         ///< the renderer's description (backend and device)
  std::string renderer_reason;  ///< why this backend (CameraBackendChoice::reason)
};

/// The backend a camera renders with and why ("renderer: raycast in the camera
/// configuration", "auto: EGL renders in software (...llvmpipe...)").
struct CameraBackendChoice {
  CameraBackend backend = CameraBackend::kEgl;  ///< never kAuto
  std::string reason;
};

/// True when an EGL context description names a software rasterizer (Mesa
/// llvmpipe, softpipe or swrast).
bool IsSoftwareGlRenderer(std::string_view egl_description);

/// The rule of `auto` given what probing EGL gave: its context description, or
/// (egl_available false) why no context could be made.
CameraBackendChoice ChooseAutoCameraBackend(bool egl_available, const std::string& egl_probe);

/// Resolves config.backend: egl and raycast as asked; auto probes EGL once
/// (DescribeEglContext with config.gl.platform) and applies ChooseAutoCameraBackend.
/// Logs the choice and its reason at info level.
CameraBackendChoice ChooseCameraBackend(const CameraConfig& config);

/// Builds the renderer of `choice.backend`: EGL over a TerrainMesh of
/// `terrain` around L (GPU memory budget enforced), or the ray-cast renderer
/// (config.raycast) over `caster` (required then: ConfigError "renderer" when
/// null; must outlive the renderer).
std::unique_ptr<SceneRenderer> MakeCameraRenderer(const CameraConfig& config,
                                                  const CameraBackendChoice& choice,
                                                  const TerrainSource& terrain,
                                                  const LandingFrame& L, const AlbedoMap* albedo,
                                                  const RayCaster* caster);
/// Same with ChooseCameraBackend(config).
std::unique_ptr<SceneRenderer> MakeCameraRenderer(const CameraConfig& config,
                                                  const TerrainSource& terrain,
                                                  const LandingFrame& L, const AlbedoMap* albedo,
                                                  const RayCaster* caster);

class Camera {
 public:
  /// `terrain` must outlive the camera (used for the below-terrain check).
  /// `choice` goes into every frame's sidecar; when its reason is empty the
  /// backend is read off the renderer and the reason says it was given.
  Camera(CameraConfig config, std::unique_ptr<SceneRenderer> renderer, const TerrainSource& terrain,
         const LandingFrame& L, CameraBackendChoice choice = {});

  /// Renders and exposes one frame at pose X_MC; `rng` supplies the noise
  /// (ignored when config.noise is false).
  CameraFrame CalcFrame(const Pose& X_MC, const Eigen::Vector3d& to_sun_M, SimTime t,
                        Rng* rng) const;
  /// Frame at a body pose: X_MC = X_MB * X_BC.
  CameraFrame CalcFrameFromBody(const Pose& X_MB, const Eigen::Vector3d& to_sun_M, SimTime t,
                                Rng* rng) const {
    return CalcFrame(X_MB * config_.mounting.X_BC(), to_sun_M, t, rng);
  }

  /// The sidecar (JSON text): time, pose X_MC (and X_LC), intrinsics, sun,
  /// exposure, validity, renderer (description, backend and the reason for it).
  std::string CalcSidecarJson(const CameraFrame& frame) const;

  const CameraConfig& config() const { return config_; }
  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  const LandingFrame& frame() const { return frame_; }
  SceneRenderer& renderer() const { return *renderer_; }
  const CameraBackendChoice& backend_choice() const { return choice_; }

 private:
  CameraConfig config_;
  CameraIntrinsics intrinsics_;
  std::unique_ptr<SceneRenderer> renderer_;
  const TerrainSource& terrain_;
  LandingFrame frame_;
  CameraBackendChoice choice_;
  RenderView ideal_view_;                     ///< all but the pose
  std::vector<Eigen::Vector2d> undistorted_;  ///< per sensor pixel (distortion only)
};

/// Where a frame's files go.
struct CameraFramePaths {
  std::filesystem::path image;    ///< .png (8 bits) or .tif (12/16 bits)
  std::filesystem::path depth;    ///< float32 .tif
  std::filesystem::path sidecar;  ///< .json
};
/// DIR/image.png (or image.tif), DIR/depth.tif, DIR/frame.json.
CameraFramePaths SingleFramePaths(const std::filesystem::path& dir, int bits);
/// DIR/NAME_000012.png (or .tif), DIR/NAME_000012_depth.tif, DIR/NAME_000012.json.
CameraFramePaths SequenceFramePaths(const std::filesystem::path& dir, const std::string& name,
                                    int index, int bits);
/// Writes image, depth and sidecar atomically.
void WriteCameraFrame(const Camera& camera, const CameraFrame& frame,
                      const CameraFramePaths& paths);

}  // namespace trnsim

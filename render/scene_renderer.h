#pragma once
// What a camera frame renderer takes and gives, independent of the backend:
// the EGL/OpenGL rasterizer (render/gl_renderer.h) and the ray-cast reference
// (render/raycast_renderer.h) both implement SceneRenderer, so the camera
// sensor (sensors/camera.h) can use either and tests compare one with the
// other pixel by pixel.
//
// Image convention: OpenCV pinhole (frame C: x right, y down, z along the
// optical axis); pixel (u, v) = (column, row), the centre of pixel (0, 0) at
// u = v = 0, row 0 at the top; buffers are row-major (v * width + u).
// Rotation convention: core/frames.h.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "core/frames.h"
#include "render/photometry.h"

namespace trnsim {

/// An ideal (undistorted) pinhole view.
struct RenderView {
  Pose X_MC = Pose::Identity();  ///< camera pose in the Moon-fixed frame
  int width = 0;
  int height = 0;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double near_m = 0.1;  ///< nearest depth drawn
  /// Throws ConfigError naming the camera key (sizes <= 0, non-finite focal lengths...).
  void Validate() const;
  /// Unit direction in C of the ray through pixel centre (u, v).
  Eigen::Vector3d CalcRayDirection_C(double u, double v) const;
};

struct RenderLighting {
  /// Unit vector from the scene toward the Sun, in M.
  Eigen::Vector3d to_sun_M = Eigen::Vector3d::UnitZ();
  PhotometryConfig photometry;
  /// Cast shadows (shadow map or shadow rays). Off: only mu0 <= 0 is dark.
  bool shadows = true;
};

/// A rendered ideal frame. depth_m is the distance along the optical axis
/// (z_C) of the surface seen in each pixel, NaN where no terrain is seen;
/// radiance is I/F (0 where no terrain); visibility is the sun visibility in
/// [0, 1] (0 in shadow or where mu0 <= 0).
struct RenderedImage {
  int width = 0;
  int height = 0;
  std::vector<float> radiance;
  std::vector<float> visibility;
  std::vector<float> depth_m;

  int CountValid() const;
  /// Pixels with terrain and visibility > 0.5.
  int CountLit() const;
};

/// Pose X_LC of a camera in the landing frame L from a position (metres, ENU)
/// and roll, pitch, yaw [rad]: R_LC = RotationFromRollPitchYaw(roll, pitch,
/// yaw) * R_LN, where R_LN is the nadir view (all angles zero): image x (C x)
/// along East, image y (C y, down the image) along South, optical axis (C z)
/// straight down. So roll tilts the view toward North, pitch toward West, and
/// yaw turns the image about the vertical. Used by `trnsim render --pose`.
Pose MakeViewPoseInL(const Eigen::Vector3d& p_LC_L, double roll_rad, double pitch_rad,
                     double yaw_rad);

class SceneRenderer {
 public:
  virtual ~SceneRenderer() = default;
  virtual RenderedImage Render(const RenderView& view, const RenderLighting& lighting) = 0;
  /// Backend and device, e.g. "EGL surfaceless: llvmpipe (LLVM 15...)".
  virtual std::string description() const = 0;
};

}  // namespace trnsim

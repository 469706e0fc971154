#pragma once
// Terrain-relative position fix: the camera position in M from registering a
// camera frame against the map database, with the attitude known onboard.
//
// 1. Prior homography: rays through a 5 x 5 grid of image pixels from the
//    prior pose X_MC are intersected with the map's DEM; their map pixels fit
//    the homography H_prior (image -> map) the registration starts from, and
//    the prior position's 1-sigma (prior_sigma_m, horizontal) gives the search
//    radius in map pixels.
// 2. Registration (trn/registration.h) with that prior; an image finer than
//    min_scale map px per image px is first reduced by an integer box filter.
// 3. Position: each correspondence of the final fit gives a terrain point P_i
//    (map pixel -> latitude, longitude, DEM height -> M) and an image ray
//    (pixel -> undistorted normalized coordinates n_i, Brown-Conrady as in
//    OpenCV). With the attitude R_MC known, the camera position c minimizes
//    sum |n_i - pi(R_MC^T (P_i - c))|^2 (pi(q) = q.xy / q.z), started from the
//    linear least-squares intersection of the rays (sum (I - u u^T)(P_i - c) =
//    0) and polished by Gauss-Newton. Covariance: s^2 (J^T J)^-1 with s^2 the
//    residual variance (2N - 3 degrees of freedom; at least min_pixel_sigma_px
//    / f), plus a floor for the map's own error, map_sigma_px map pixels
//    horizontally and twice that vertically, in the map centre's ENU.
// A fix is rejected (valid = false with the reason) when the registration
// fails, fewer than 6 correspondences hit the DEM, or the position is farther
// from the prior than prior_sigma_count * prior_sigma_m (horizontal) allows.
// With registration.reject_outside_prior false the last (and the
// registration's centre check against the prior) only flags the fix,
// outside_prior: a navigation filter then judges it against its own
// covariance, and one whose estimate has drifted beyond its claimed
// uncertainty can still be given the truth.
//
// Rotation convention: core/frames.h (R_AB maps B-coordinates to A).

#include <Eigen/Core>

#include <filesystem>
#include <string>

#include "core/frames.h"
#include "trn/map_database.h"
#include "trn/registration.h"

namespace trnsim::trn {

/// An ideal pinhole camera with Brown-Conrady distortion (OpenCV's model).
struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
  /// Undistorted normalized coordinates (x/z, y/z) of a pixel.
  Eigen::Vector2d CalcNormalized(const Eigen::Vector2d& px) const;
  /// Unit ray in C through a pixel.
  Eigen::Vector3d CalcRay_C(const Eigen::Vector2d& px) const;
};

/// What a frame's JSON sidecar (sensors/camera.h, `trnsim render`) gives TRN.
struct FrameSidecar {
  double t_s = 0.0;
  Pose X_MC = Pose::Identity();
  PinholeCamera camera;
  double site_lat_rad = 0.0;
  double site_lon_rad = 0.0;
};
/// Reads X_MC, intrinsics, distortion and the landing frame. Throws DataError.
FrameSidecar ReadFrameSidecar(const std::filesystem::path& path);

struct FixConfig {
  RegistrationConfig registration;
  double prior_sigma_m = 300.0;  ///< horizontal 1-sigma of the prior position
  double prior_sigma_count = 3.0;
  double min_pixel_sigma_px = 0.3;
  double map_sigma_px = 0.25;
  /// Below this many map px per image px (from the prior), the image is
  /// reduced by the integer factor ceil(min_scale / scale) first.
  double min_scale = 0.5;
  /// Throws ConfigError naming the field.
  void Validate() const;
};

struct PositionFix {
  bool valid = false;
  std::string reason;
  RegistrationResult registration;
  Eigen::Vector3d p_MC_M = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Matrix3d cov_p_M = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int points = 0;                ///< correspondences used
  int downsample = 1;            ///< integer reduction of the image before registering
  double residual_rms_px = 0.0;  ///< reprojection RMS [image px]
  double runtime_ms = 0.0;       ///< prior + registration + solve
  /// Horizontal distance from the prior over the prior's 1-sigma.
  double prior_offset_sigma = std::numeric_limits<double>::quiet_NaN();
  /// Beyond prior_sigma_count sigma of the prior (kept: registration.reject_outside_prior
  /// false).
  bool outside_prior = false;

  /// JSON: status, reason, method, inliers, score, runtime_ms, p_MC_M, cov_p_M,
  /// p_LC_L, cov_p_L, sigma_enu_m (L of `L`), the prior and the registration.
  std::string ToJson(const LandingFrame& L, const Eigen::Vector3d& prior_p_MC_M) const;
};

/// Computes fixes against one map database (keeps the map's registrar).
class PositionFixer {
 public:
  /// `map` must outlive the fixer.
  PositionFixer(const MapDatabase& map, FixConfig config = {});
  ~PositionFixer();

  /// H_prior: the homography image -> map of the prior pose (see step 1);
  /// *ok false when fewer than 4 grid rays hit the map.
  Eigen::Matrix3d CalcPriorHomography(const PinholeCamera& camera, const Pose& X_MC,
                                      bool* ok) const;
  PositionFix CalcFix(const GrayImage& image, const PinholeCamera& camera, const Pose& X_MC_prior);

  const FixConfig& config() const { return config_; }
  /// Sets the prior's horizontal 1-sigma for the next fixes (> 0): a prior
  /// from a navigation filter whose uncertainty changes along the descent.
  void set_prior_sigma_m(double sigma_m);

 private:
  const MapDatabase& map_;
  FixConfig config_;
  ImageRegistrar registrar_;
};

}  // namespace trnsim::trn

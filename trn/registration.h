#pragma once
// Image-to-map registration: the homography H that takes a pixel of a descent
// (or orbital) image to a pixel of an orthorectified map image, with a
// Ceres-style summary, success or not.
//
// Pixel convention: OpenCV's, (x, y) = (column, row), the centre of pixel
// (0, 0) at (0, 0). H is row-major 3x3 with H(2, 2) = 1: a map point
// [x_m, y_m, 1] ~ H [x_i, y_i, 1].
//
// Two families, so users can compare them:
//  - Feature based (kOrb, kAkaze, kSift): keypoints and descriptors of the map
//    (computed once per map and method, kept by the registrar) and of the
//    image, nearest two neighbours per image descriptor and Lowe's ratio test,
//    then a RANSAC homography.
//  - Correlation based (kNcc), as the Mars 2020 Lander Vision System does: the
//    image is warped into the map plane with an initial homography (the
//    navigation prior when given, else the best of a coarse search over
//    rotation and scale by FFT normalized cross-correlation on a reduced
//    pyramid level), then matched by normalized cross-correlation.
// Both families end in the same fine stage: a grid of image templates is
// correlated against the map warped into the image frame by the current
// homography (sub-pixel parabola peaks), and the homography is re-fitted to
// those correspondences robustly (RANSAC, then least squares on the inliers),
// twice with shrinking search windows. kAuto runs ORB, then AKAZE, SIFT and NCC
// in turn until one is accepted.
//
// No fix is better than a wrong fix. A solution is rejected (status failed,
// with its reason) when
//  - the image or the map lacks texture (robust contrast below a threshold);
//  - there are too few matches or inliers (a 4-point RANSAC "solution" with 4
//    inliers is degenerate), or too small an inlier fraction;
//  - the geometry is implausible: the local Jacobian of H at the image centre
//    is mirrored (det < 0), anisotropic, outside the scale range, or varies too
//    much over the image (perspective beyond what a camera looking at the
//    ground gives); the image footprint overlaps the map too little;
//  - with a prior, the image centre in the map is farther from the prior than
//    its uncertainty allows, or the scale or rotation disagree with the prior
//    homography;
//  - the dense check fails: the normalized cross-correlation of the (band-
//    passed) image warped into the map against the map, over the overlap, is
//    below min_dense_ncc. Its value is the result's score.
//
// Determinism: the same inputs give bit-identical results (OpenCV's RANSAC
// uses a fixed seed; the registrar runs OpenCV on `threads` threads, 1 by
// default, which also makes the timing that of one core).

#include <Eigen/Core>

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "render/image_io.h"

namespace trnsim::trn {

/// A single-band image of any range (8-, 12- or 16-bit DN, or I/F); the
/// registration normalizes contrast itself.
using GrayImage = Image<float>;

enum class RegistrationMethod { kOrb, kAkaze, kSift, kNcc, kAuto };
/// "orb", "akaze", "sift", "ncc", "auto".
std::string RegistrationMethodToString(RegistrationMethod method);
/// Throws ConfigError (key "method") for an unknown name.
RegistrationMethod StringToRegistrationMethod(std::string_view name);

enum class RegistrationStatus { kOk, kFailed };
/// "ok" or "failed".
std::string RegistrationStatusToString(RegistrationStatus status);

struct RegistrationConfig {
  RegistrationMethod method = RegistrationMethod::kAuto;
  /// OpenCV threads while registering (cv::setNumThreads); 1 = one core.
  int threads = 1;
  // --- feature family ---
  int max_image_features = 3000;  ///< AKAZE and SIFT
  int max_map_features = 20000;
  int orb_max_image_features = 1500;  ///< ORB (its matching dominates its time)
  int orb_max_map_features = 12000;
  double ratio_test = 0.8;
  double ransac_threshold_px = 4.0;  ///< in map pixels
  int ransac_max_iterations = 5000;
  // --- correlation family (coarse search without a prior homography) ---
  int coarse_max_size_px = 320;  ///< the map's longer side on the coarse level
  double coarse_rotation_range_deg = 45.0;
  double coarse_rotation_step_deg = 7.5;
  double coarse_scale_min = 0.5;  ///< map pixels per image pixel
  double coarse_scale_max = 1.6;
  double coarse_scale_step = 1.15;  ///< ratio between scale hypotheses
  // --- fine stage ---
  int fine_grid = 8;           ///< templates per side
  int fine_template_px = 41;   ///< template edge (odd)
  int fine_search_px = 12;     ///< first pass half-width; the second uses a quarter
  double fine_min_ncc = 0.55;  ///< a template's correlation peak to be kept
  double fine_ransac_threshold_px = 1.5;
  // --- rejection ---
  double min_contrast = 1e-3;  ///< robust spread (p99 - p1) over the median level
  int min_inliers = 15;
  double min_inlier_fraction = 0.05;
  double min_scale = 0.2;  ///< map pixels per image pixel
  double max_scale = 5.0;
  double max_anisotropy = 1.6;       ///< ratio of the Jacobian's singular values
  double max_scale_variation = 1.8;  ///< across the image corners
  double min_overlap = 0.15;         ///< fraction of the image inside the map
  double min_dense_ncc = 0.25;
  /// Prior consistency: scale ratio and rotation to the prior homography.
  double prior_scale_tolerance = 0.2;
  double prior_rotation_tolerance_deg = 12.0;
  double prior_sigma_count = 3.0;  ///< centre within this many sigma (+ 2 px)
  /// true: a solution whose centre lies farther from the prior's than
  /// prior_sigma_count sigma (+ 2 px) is refused; false: it is kept with
  /// RegistrationResult::outside_prior set, for a filter downstream to judge
  /// against its own covariance (a prior from an overconfident estimate would
  /// otherwise refuse the true match for ever).
  bool reject_outside_prior = true;

  /// Throws ConfigError naming the field for values out of range.
  void Validate() const;
};

/// What is known before registration (all optional).
struct RegistrationPrior {
  /// The image centre in the map [px] and its 1-sigma uncertainty per axis.
  bool has_center = false;
  Eigen::Vector2d center_in_map_px = Eigen::Vector2d::Zero();
  double center_sigma_px = 0.0;
  /// A prior homography (from the navigation pose and attitude): the
  /// correlation family starts from it; every method is checked against its
  /// scale and rotation.
  bool has_homography = false;
  Eigen::Matrix3d H_map_image = Eigen::Matrix3d::Identity();
};

/// One image-to-map correspondence used in the final fit.
struct Correspondence {
  Eigen::Vector2d image_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d map_px = Eigen::Vector2d::Zero();
};

/// The Ceres-style summary of one registration.
struct RegistrationResult {
  RegistrationStatus status = RegistrationStatus::kFailed;
  std::string reason;                                     ///< empty when ok
  RegistrationMethod method = RegistrationMethod::kAuto;  ///< the method that gave this result
  Eigen::Matrix3d H_map_image = Eigen::Matrix3d::Identity();
  int matches = 0;     ///< candidate matches (after the ratio test, or correlation peaks)
  int inliers = 0;     ///< correspondences of the final fit
  double score = 0.0;  ///< dense NCC of the warped image against the map
  Eigen::Vector2d image_center_in_map_px = Eigen::Vector2d::Zero();
  /// RMS of the final fit's residuals [map px].
  double residual_rms_px = 0.0;
  /// The centre lies beyond the prior's limit (kept: reject_outside_prior false).
  bool outside_prior = false;
  double runtime_ms = 0.0;
  std::vector<Correspondence> correspondences;  ///< the final fit's inliers

  bool ok() const { return status == RegistrationStatus::kOk; }
  /// One line: "ok orb: 412 inliers, score 0.81, centre (512.3, 498.1) px, 41 ms".
  std::string BriefReport() const;
  /// The JSON of `trnsim trn register` (status, reason, method, homography,
  /// inliers, matches, score, image_center_in_map_px, residual_rms_px, runtime_ms).
  std::string ToJson() const;
};

/// Registers images against one map; keeps the map's pyramid and features
/// between calls (so Register is not thread-safe on one registrar).
class ImageRegistrar {
 public:
  /// Throws ConfigError from config.Validate(), DataError for an empty map.
  explicit ImageRegistrar(GrayImage map, RegistrationConfig config = {});
  ~ImageRegistrar();
  ImageRegistrar(const ImageRegistrar&) = delete;
  ImageRegistrar& operator=(const ImageRegistrar&) = delete;

  /// Registers `image` with the configured method.
  RegistrationResult Register(const GrayImage& image, const RegistrationPrior& prior = {});
  /// The same with another method.
  RegistrationResult Register(const GrayImage& image, const RegistrationPrior& prior,
                              RegistrationMethod method);

  const RegistrationConfig& config() const { return config_; }
  const GrayImage& map() const { return map_; }

 private:
  struct Impl;
  GrayImage map_;
  RegistrationConfig config_;
  std::unique_ptr<Impl> impl_;
};

/// Reads band 1 of a grayscale image (PNG, TIFF, PGM; 8 or 16 bits, or float
/// TIFF); colour images are converted to grey. Throws DataError.
GrayImage LoadGrayImage(const std::filesystem::path& path);

/// Applies H to a pixel.
Eigen::Vector2d ApplyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p);

}  // namespace trnsim::trn

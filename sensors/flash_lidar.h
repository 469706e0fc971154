#pragma once
// Flash LIDAR: a rows x cols range image of the terrain per frame,
// cast on a RayCaster (the Embree scene in a run).
//
// Pixels. Sensor frame S: boresight +z, image columns along +x, rows along +y
// (x right, y down). Pixel (row i, col j) looks along the pinhole direction
//   x_n = (j + 0.5 - cols/2) / fx,  y_n = (i + 0.5 - rows/2) / fy,  d_S = normalize(x_n, y_n, 1)
// with fx = (cols/2) / tan(fov_x/2), fy = (rows/2) / tan(fov_y/2).
//
// Footprint. Each pixel's beam diverges with full angle `beam_divergence`: it
// is sampled by `subrays` rays on a Vogel (sunflower) disk filling the cone
// (sub-ray k at angle theta_k = (divergence/2) sqrt((k + 0.5)/n) from the pixel
// direction, azimuth k * 137.508 deg; one sub-ray = the pixel direction). The
// pixel's truth range is the mean of the sub-ray ranges that return (at least
// min_return_fraction of them must, else no return): a wide footprint on a
// slope averages over the slope, as a real pulse's centroid does. The spread
// (max - min sub-ray range) is kept per pixel.
//
// Measurement: range = truth + N(0, range_noise_sigma_m) (+ quantization when
// range_resolution_m > 0); no return (NaN) outside [min_range_m, max_range_m],
// on a dropout (probability dropout_probability per pixel) or when the
// footprint misses. Random draws (one normal, one uniform per pixel, in pixel
// order) are made for every pixel whatever happens, so the stream stays
// aligned: identical seeds give identical frames.
//
// Timing. Pixel timestamps t + tau(i, j): scan "flash" with readout_time_s = 0
// is a global shutter (tau = 0); with readout_time_s > 0 rows are read out in
// turn (rolling, tau = i / rows * readout); scan "raster" steers one beam over
// the pixels in a serpentine (boustrophedon) row order, tau = k / (rows cols) *
// readout (readout defaults to 1 / rate_hz). Each pixel is cast from the pose
// of S at its own time (BodyMotion), so motion during a frame shows in the
// image and in cloud_S; cloud_M is each point placed with its own pose, i.e.
// motion-compensated.
//
// Rotation convention: core/frames.h (R_AB maps B-coordinates to A).

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "core/rng.h"
#include "core/sim_time.h"
#include "render/ray_caster.h"
#include "sensors/lidar_common.h"

namespace trnsim {

enum class ScanPattern { kFlash, kRaster };
std::string ScanPatternToString(ScanPattern p);
/// "flash" or "raster"; throws std::invalid_argument otherwise.
ScanPattern StringToScanPattern(std::string_view name);

struct FlashLidarConfig {
  std::string name = "flash_lidar";
  int rows = 128;
  int cols = 128;
  double fov_x_rad = 20.0 * kDegToRad;
  double fov_y_rad = 20.0 * kDegToRad;
  double rate_hz = 30.0;
  double min_range_m = 1.0;
  double max_range_m = 1000.0;
  double range_noise_sigma_m = 0.02;
  double range_resolution_m = 0.0;  ///< quantization step (0: none)
  /// Full divergence angle of a pixel's beam (0: a thin ray; YAML
  /// beam_divergence_mrad).
  double beam_divergence_rad = 1.0e-3;
  int subrays = 4;
  double min_return_fraction = 0.5;
  double dropout_probability = 0.0;
  ScanPattern scan = ScanPattern::kFlash;
  double readout_time_s = 0.0;  ///< raster: 0 means 1 / rate_hz
  MountingConfig mounting;
  bool write_ply = true;  ///< also write cloud_S.ply / cloud_M.ply
};

/// Keys: name, resolution [cols, rows], fov_deg [x, y], rate_hz, min_range_m,
/// max_range_m, range_noise_sigma_m, range_resolution_m, beam_divergence_mrad,
/// subrays, min_return_fraction, dropout_probability, scan (flash|raster),
/// readout_time_s, mounting {...}, write_ply. All optional; Finish()es.
FlashLidarConfig LoadFlashLidarConfig(const ConfigNode& node);
FlashLidarConfig LoadFlashLidarConfigFile(const std::filesystem::path& path);

struct FlashLidarFrame {
  SimTime t;  ///< frame start
  int rows = 0;
  int cols = 0;
  Pose X_MS = Pose::Identity();      ///< pose of S at the frame start
  std::vector<float> range_m;        ///< rows*cols, row-major; NaN = no return
  std::vector<float> truth_range_m;  ///< noise-free footprint mean (NaN when the footprint missed)
  std::vector<float> spread_m;       ///< max - min sub-ray range (NaN when no sub-ray returned)
  std::vector<float> time_offset_s;  ///< per-pixel timestamp - t
  // Point cloud of the returns (one point per valid pixel, pixel order).
  std::vector<Eigen::Vector3f> points_S;  ///< in S at the pixel's time (boresight +z)
  std::vector<Eigen::Vector3d> points_M;  ///< Moon-fixed
  std::vector<int32_t> point_pixel;       ///< row * cols + col
  std::vector<float> point_time_s;        ///< time offset of the point
  int valid_count() const { return static_cast<int>(points_S.size()); }
};

class FlashLidar {
 public:
  /// `rng` gives the per-pixel noise and dropouts.
  FlashLidar(const FlashLidarConfig& config, Rng rng);

  /// One frame starting at motion.truth.t.
  FlashLidarFrame CalcFrame(const BodyMotion& motion, const RayCaster& caster);
  /// One frame from a fixed pose of S in M (no motion; offline frames).
  FlashLidarFrame CalcFrameAt(const Pose& X_MS, SimTime t, const RayCaster& caster);

  /// Unit pixel direction in S.
  Eigen::Vector3d CalcPixelDirection(int row, int col) const;
  /// The sub-ray directions of a pixel whose centre direction is d_S.
  std::vector<Eigen::Vector3d> CalcSubRayDirections(const Eigen::Vector3d& d_S) const;
  /// Per-pixel timestamp offsets (row-major).
  std::vector<float> CalcTimeOffsets() const;
  double fx() const;
  double fy() const;

  const FlashLidarConfig& config() const { return config_; }
  SimTime period() const { return SimTime::PeriodOfRate(config_.rate_hz); }

 private:
  FlashLidarFrame Cast(const BodyMotion* motion, const Pose& X_MS_fixed, SimTime t,
                       const RayCaster& caster);
  FlashLidarConfig config_;
  Rng rng_;
  Pose X_BS_;
};

}  // namespace trnsim

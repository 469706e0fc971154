#include "sensors/flash_lidar.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/memory.h"

namespace trnsim {

namespace {
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr double kGoldenAngle_rad = 2.399963229728653;  // pi (3 - sqrt 5)

int ReadCount(const ConfigNode& node, std::string_view key, double value, int lo, int hi) {
  if (value != std::floor(value)) node.Fail(key, "must be an integer");
  node.CheckRange(key, value, lo, hi);
  return static_cast<int>(value);
}
}  // namespace

std::string ScanPatternToString(ScanPattern p) {
  return p == ScanPattern::kFlash ? "flash" : "raster";
}

ScanPattern StringToScanPattern(std::string_view name) {
  if (name == "flash") return ScanPattern::kFlash;
  if (name == "raster") return ScanPattern::kRaster;
  throw std::invalid_argument("unknown scan pattern '" + std::string(name) + "' (flash, raster)");
}

FlashLidarConfig LoadFlashLidarConfig(const ConfigNode& node) {
  FlashLidarConfig c;
  node.Read("name", &c.name);
  if (node.Has("resolution")) {
    std::vector<double> res;
    node.Read("resolution", &res);
    if (res.size() != 2) node.Fail("resolution", "expected [cols, rows]");
    // Limits: a frame holds about kLidarBytesPerBeam per beam (range, the
    // points in S and M, times, the preview); refuse what cannot be held.
    constexpr double kLidarBytesPerBeam = 64.0;
    const double beams = std::max(res[0], 0.0) * std::max(res[1], 0.0);
    const std::string what =
        fmt::format("{:.0f} x {:.0f} beams at {} B a beam", res[0], res[1], kLidarBytesPerBeam);
    if (res[0] > 8192 || res[1] > 8192) {
      node.Fail("resolution", fmt::format("a frame of {} needs {}; at most 8192 beams a side", what,
                                          FormatBytes(kLidarBytesPerBeam * beams)));
    }
    const std::string too_big = CheckMemoryBudget(kLidarBytesPerBeam * beams, what);
    if (!too_big.empty()) node.Fail("resolution", "the flash LIDAR " + too_big);
    c.cols = ReadCount(node, "resolution", res[0], 1, 8192);
    c.rows = ReadCount(node, "resolution", res[1], 1, 8192);
  }
  if (node.Has("fov_deg")) {
    Eigen::Vector2d fov;
    node.Read("fov_deg", &fov);
    node.CheckRange("fov_deg", fov[0], 0.0, 170.0, true);
    node.CheckRange("fov_deg", fov[1], 0.0, 170.0, true);
    c.fov_x_rad = fov[0] * kDegToRad;
    c.fov_y_rad = fov[1] * kDegToRad;
  }
  node.Read("rate_hz", &c.rate_hz);
  node.CheckRange("rate_hz", c.rate_hz, 0.0, 10000.0, true);
  node.Read("min_range_m", &c.min_range_m);
  node.Read("max_range_m", &c.max_range_m);
  node.CheckPositive("max_range_m", c.max_range_m);
  node.CheckRange("min_range_m", c.min_range_m, 0.0, c.max_range_m, false, true);
  node.Read("range_noise_sigma_m", &c.range_noise_sigma_m);
  node.CheckRange("range_noise_sigma_m", c.range_noise_sigma_m, 0.0, 1e3);
  node.Read("range_resolution_m", &c.range_resolution_m);
  node.CheckRange("range_resolution_m", c.range_resolution_m, 0.0, 1e3);
  double div_mrad = c.beam_divergence_rad * 1e3;
  node.Read("beam_divergence_mrad", &div_mrad);
  node.CheckRange("beam_divergence_mrad", div_mrad, 0.0, 200.0);
  c.beam_divergence_rad = div_mrad * 1e-3;
  double subrays = c.subrays;
  if (node.Has("subrays")) {
    node.Read("subrays", &subrays);
    c.subrays = ReadCount(node, "subrays", subrays, 1, 256);
  }
  node.Read("min_return_fraction", &c.min_return_fraction);
  node.CheckRange("min_return_fraction", c.min_return_fraction, 0.0, 1.0, true);
  node.Read("dropout_probability", &c.dropout_probability);
  node.CheckRange("dropout_probability", c.dropout_probability, 0.0, 1.0, false, true);
  std::string scan = ScanPatternToString(c.scan);
  node.Read("scan", &scan);
  try {
    c.scan = StringToScanPattern(scan);
  } catch (const std::invalid_argument& e) {
    node.Fail("scan", e.what());
  }
  node.Read("readout_time_s", &c.readout_time_s);
  node.CheckRange("readout_time_s", c.readout_time_s, 0.0, 100.0);
  if (node.Has("mounting")) c.mounting = LoadMountingConfig(node.Child("mounting"));
  node.Read("write_ply", &c.write_ply);
  node.Finish();
  return c;
}

FlashLidarConfig LoadFlashLidarConfigFile(const std::filesystem::path& path) {
  return LoadFlashLidarConfig(ConfigNode::LoadFile(path));
}

FlashLidar::FlashLidar(const FlashLidarConfig& config, Rng rng)
    : config_(config), rng_(rng), X_BS_(config.mounting.X_BS()) {}

double FlashLidar::fx() const { return 0.5 * config_.cols / std::tan(0.5 * config_.fov_x_rad); }
double FlashLidar::fy() const { return 0.5 * config_.rows / std::tan(0.5 * config_.fov_y_rad); }

Eigen::Vector3d FlashLidar::CalcPixelDirection(int row, int col) const {
  const double xn = (col + 0.5 - 0.5 * config_.cols) / fx();
  const double yn = (row + 0.5 - 0.5 * config_.rows) / fy();
  return Eigen::Vector3d(xn, yn, 1.0).normalized();
}

std::vector<Eigen::Vector3d> FlashLidar::CalcSubRayDirections(const Eigen::Vector3d& d) const {
  const int n = config_.subrays;
  const double half = 0.5 * config_.beam_divergence_rad;
  if (n == 1 || half == 0.0) return std::vector<Eigen::Vector3d>(n, d);
  const Eigen::Vector3d e1 = (Eigen::Vector3d::UnitX() - d.x() * d).normalized();
  const Eigen::Vector3d e2 = d.cross(e1);
  std::vector<Eigen::Vector3d> out;
  out.reserve(n);
  for (int k = 0; k < n; ++k) {
    const double theta = half * std::sqrt((k + 0.5) / n);
    const double phi = k * kGoldenAngle_rad;
    out.push_back((d + std::tan(theta) * (std::cos(phi) * e1 + std::sin(phi) * e2)).normalized());
  }
  return out;
}

std::vector<float> FlashLidar::CalcTimeOffsets() const {
  const int rows = config_.rows, cols = config_.cols;
  std::vector<float> tau(static_cast<size_t>(rows) * cols, 0.0f);
  if (config_.scan == ScanPattern::kFlash) {
    if (config_.readout_time_s > 0.0) {
      for (int i = 0; i < rows; ++i) {
        for (int j = 0; j < cols; ++j) {
          tau[static_cast<size_t>(i) * cols + j] =
              static_cast<float>(config_.readout_time_s * i / rows);
        }
      }
    }
    return tau;
  }
  const double readout =
      config_.readout_time_s > 0.0 ? config_.readout_time_s : 1.0 / config_.rate_hz;
  const double n = static_cast<double>(rows) * cols;
  for (int i = 0; i < rows; ++i) {
    for (int k = 0; k < cols; ++k) {
      const int j = (i % 2 == 0) ? k : cols - 1 - k;  // serpentine
      tau[static_cast<size_t>(i) * cols + j] =
          static_cast<float>(readout * (static_cast<double>(i) * cols + k) / n);
    }
  }
  return tau;
}

FlashLidarFrame FlashLidar::CalcFrame(const BodyMotion& motion, const RayCaster& caster) {
  return Cast(&motion, Pose::Identity(), motion.truth.t, caster);
}

FlashLidarFrame FlashLidar::CalcFrameAt(const Pose& X_MS, SimTime t, const RayCaster& caster) {
  return Cast(nullptr, X_MS, t, caster);
}

FlashLidarFrame FlashLidar::Cast(const BodyMotion* motion, const Pose& X_MS_fixed, SimTime t,
                                 const RayCaster& caster) {
  const int rows = config_.rows, cols = config_.cols, n = config_.subrays;
  const size_t npix = static_cast<size_t>(rows) * cols;
  FlashLidarFrame f;
  f.t = t;
  f.rows = rows;
  f.cols = cols;
  f.time_offset_s = CalcTimeOffsets();
  auto pose_at = [&](double tau) -> Pose {
    return motion ? Pose(motion->CalcX_MB(tau) * X_BS_) : X_MS_fixed;
  };
  f.X_MS = pose_at(0.0);

  // All sub-rays, pixel-major (neighbouring rays are coherent for packets).
  std::vector<Ray> rays(npix * n);
  std::vector<Pose> pixel_pose(motion ? npix : 0);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const size_t p = static_cast<size_t>(i) * cols + j;
      const Pose X = motion ? pose_at(f.time_offset_s[p]) : f.X_MS;
      if (motion) pixel_pose[p] = X;
      const std::vector<Eigen::Vector3d> dirs = CalcSubRayDirections(CalcPixelDirection(i, j));
      for (int k = 0; k < n; ++k) {
        Ray& r = rays[p * n + k];
        r.origin_M = X.translation();
        r.dir_M = X.linear() * dirs[k];
        r.max_range_m = config_.max_range_m * 1.01;
      }
    }
  }
  std::vector<RayHit> hits;
  caster.CastRays(rays, &hits);

  f.range_m.assign(npix, kNaNf);
  f.truth_range_m.assign(npix, kNaNf);
  f.spread_m.assign(npix, kNaNf);
  const int need = std::max(1, static_cast<int>(std::ceil(config_.min_return_fraction * n - 1e-9)));
  for (size_t p = 0; p < npix; ++p) {
    // Draws first, for every pixel.
    const double noise = rng_.Normal();
    const double u_drop = rng_.Uniform();
    double sum = 0.0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
    int got = 0;
    for (int k = 0; k < n; ++k) {
      const RayHit& h = hits[p * n + k];
      if (!h.hit) continue;
      sum += h.range_m;
      lo = std::min(lo, h.range_m);
      hi = std::max(hi, h.range_m);
      ++got;
    }
    if (got == 0) continue;
    f.spread_m[p] = static_cast<float>(hi - lo);
    if (got < need) continue;
    const double truth = sum / got;
    f.truth_range_m[p] = static_cast<float>(truth);
    if (truth < config_.min_range_m || truth > config_.max_range_m) continue;
    if (u_drop < config_.dropout_probability) continue;
    double r = truth + config_.range_noise_sigma_m * noise;
    if (config_.range_resolution_m > 0.0) {
      r = std::round(r / config_.range_resolution_m) * config_.range_resolution_m;
    }
    if (!(r > 0.0)) continue;
    f.range_m[p] = static_cast<float>(r);
    const int i = static_cast<int>(p / cols), j = static_cast<int>(p % cols);
    const Eigen::Vector3d p_S = r * CalcPixelDirection(i, j);
    const Pose& X = motion ? pixel_pose[p] : f.X_MS;
    f.points_S.push_back(p_S.cast<float>());
    f.points_M.push_back(X * p_S);
    f.point_pixel.push_back(static_cast<int32_t>(p));
    f.point_time_s.push_back(f.time_offset_s[p]);
  }
  return f;
}

}  // namespace trnsim

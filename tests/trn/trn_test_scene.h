#pragma once
// Test scenes for trn/: procedural terrain, its rendered map, and images made
// from it by known homographies (with other sun, noise and blur).

#include <Eigen/Core>

#include <cmath>
#include <memory>
#include <random>

#include "env/procedural.h"
#include "trn/map_database.h"
#include "trn/registration.h"

namespace trnsim::trn::testing {

/// Procedural terrain of `size_m` x `size_m` around (0, 0) at `res_m` posts.
inline std::unique_ptr<RasterTerrain> MakeTestTerrain(uint64_t seed, double size_m = 2400.0,
                                                      double res_m = 4.0) {
  ProceduralTerrainConfig c;
  c.size_east_m = size_m;
  c.size_north_m = size_m;
  c.resolution_m = res_m;
  c.seed = seed;
  c.craters.d_max_m = 500.0;
  c.rocks.enabled = false;
  c.roughness.rms_m = 2.0;
  c.roughness.reference_scale_m = 400.0;
  return MakeProceduralTerrainSource(c);
}

inline MapConfig TestMapConfig(double size_m = 2048.0, double gsd_m = 4.0, double sun_az_deg = 90,
                               double sun_el_deg = 25) {
  MapConfig m;
  m.size_east_m = size_m;
  m.size_north_m = size_m;
  m.gsd_m = gsd_m;
  m.sun_azimuth_rad = sun_az_deg * kDegToRad;
  m.sun_elevation_rad = sun_el_deg * kDegToRad;
  return m;
}

/// Bilinear sample of `img` at (x, y); NaN outside.
inline double SampleBilinear(const GrayImage& img, double x, double y) {
  if (!(x >= 0 && y >= 0 && x <= img.width - 1 && y <= img.height - 1)) return std::nan("");
  const int x0 = std::min(static_cast<int>(x), img.width - 2);
  const int y0 = std::min(static_cast<int>(y), img.height - 2);
  const double fx = x - x0, fy = y - y0;
  auto at = [&](int r, int c) { return img.pixels[static_cast<size_t>(r) * img.width + c]; };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
         fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

/// The image of `width` x `height` whose pixel p shows map point H p
/// (0 outside the map), with Gaussian noise of `noise_sigma` (in map units).
inline GrayImage WarpFromMap(const GrayImage& map, const Eigen::Matrix3d& H_map_image, int width,
                             int height, double noise_sigma = 0.0, uint64_t seed = 1) {
  GrayImage out;
  out.width = width;
  out.height = height;
  out.pixels.resize(static_cast<size_t>(width) * height);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      const Eigen::Vector2d m = ApplyHomography(H_map_image, {double(c), double(r)});
      const double v = SampleBilinear(map, m.x(), m.y());
      out.pixels[static_cast<size_t>(r) * width + c] =
          static_cast<float>((std::isfinite(v) ? v : 0.0) + noise_sigma * n(rng));
    }
  }
  return out;
}

/// Box blur of radius r (r = 0: a copy).
inline GrayImage Blur(const GrayImage& in, int r) {
  GrayImage out = in;
  if (r <= 0) return out;
  for (int y = 0; y < in.height; ++y) {
    for (int x = 0; x < in.width; ++x) {
      double s = 0;
      int n = 0;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int yy = std::clamp(y + dy, 0, in.height - 1),
                    xx = std::clamp(x + dx, 0, in.width - 1);
          s += in.pixels[static_cast<size_t>(yy) * in.width + xx];
          ++n;
        }
      }
      out.pixels[static_cast<size_t>(y) * in.width + x] = static_cast<float>(s / n);
    }
  }
  return out;
}

/// H taking image pixels to map pixels: the image centre at `center_map`,
/// rotated by theta, `scale` map pixels per image pixel, and a projective
/// tilt (px, py) [1/px] about the image centre.
inline Eigen::Matrix3d MakeHomography(int width, int height, const Eigen::Vector2d& center_map,
                                      double theta_rad, double scale, double px = 0.0,
                                      double py = 0.0) {
  Eigen::Matrix3d Tc = Eigen::Matrix3d::Identity();
  Tc(0, 2) = -0.5 * (width - 1);
  Tc(1, 2) = -0.5 * (height - 1);
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
  P(2, 0) = px;
  P(2, 1) = py;
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(0, 0) = scale * std::cos(theta_rad);
  S(0, 1) = -scale * std::sin(theta_rad);
  S(1, 0) = scale * std::sin(theta_rad);
  S(1, 1) = scale * std::cos(theta_rad);
  Eigen::Matrix3d Tm = Eigen::Matrix3d::Identity();
  Tm(0, 2) = center_map.x();
  Tm(1, 2) = center_map.y();
  Eigen::Matrix3d H = Tm * S * P * Tc;
  return H / H(2, 2);
}

/// Largest distance [map px] between the two homographies' images of a
/// 9 x 9 grid over the inner 80 % of the image.
inline double MaxHomographyError(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, int width,
                                 int height) {
  double e = 0;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      const Eigen::Vector2d p(width * (0.1 + 0.8 * i / 8.0), height * (0.1 + 0.8 * j / 8.0));
      e = std::max(e, (ApplyHomography(a, p) - ApplyHomography(b, p)).norm());
    }
  }
  return e;
}

}  // namespace trnsim::trn::testing

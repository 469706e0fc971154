#pragma once
// Photometry: the one place where surface reflectance is defined. The ray-cast
// reference renderer (render/raycast_renderer.h) calls these functions; the
// EGL renderer (render/gl_renderer.h) compiles the GLSL text produced by
// PhotometryGlsl(), which is generated from the same constants, and a test
// (tests/render/gl_renderer_test.cpp, PhotometryGpuMatchesCpu) evaluates both
// over a grid of geometries and requires them to agree.
//
// Quantity rendered: the radiance factor I/F (radiance over the radiance of a
// perfect Lambertian disc at normal incidence, F = solar irradiance / pi),
//
//   I/F = albedo * [ v * R(mu0, mu, g) / R(cos 30deg, 1, 30deg) + ambient ],
//
// where v is the sun visibility (0 in a cast shadow), mu0 = cos i, mu = cos e,
// g the phase angle, and R the model's reflectance. Every model is normalized
// to 1 at the standard geometry i = 30 deg, e = 0 deg, g = 30 deg (McEwen
// 1991), so that `albedo` is the normal albedo (I/F at the standard geometry)
// whatever the model. `ambient` is a small isotropic earthshine term (there is
// no sky light on the Moon).
//
// Models (REFERENCE.md, "Terrain and photometry facts"):
//   Lambert:            R = mu0
//   Lommel-Seeliger:    R = mu0 / (mu0 + mu)
//   Lunar-Lambert:      R = mu0 [(1 - L) + 2 L / (mu0 + mu)],
//                       L(g) = 1 - 0.019 g + 2.42e-4 g^2 - 1.46e-6 g^3 (g in deg)
//   Hapke (1981/1993):  R = pi r, r = w/(4 pi) mu0/(mu0 + mu)
//                       [(1 + B(g)) P(g) + H(mu0) H(mu) - 1],
//                       B(g) = B0 / (1 + tan(g/2)/h), P = Henyey-Greenstein(b),
//                       H(x) = (1 + 2x)/(1 + 2x sqrt(1 - w)); no macroscopic
//                       roughness term.

#include <Eigen/Core>

#include <string>
#include <string_view>
#include <vector>

namespace trnsim {

enum class PhotometricModel { kLambert, kLommelSeeliger, kLunarLambert, kHapke };
std::string PhotometricModelToString(PhotometricModel model);
/// "lambert", "lommel_seeliger", "lunar_lambert", "hapke"; throws ConfigError.
PhotometricModel StringToPhotometricModel(std::string_view name);

/// McEwen's polynomial coefficients of L(g), g in degrees (the single source of
/// truth for the C++ and GLSL versions).
struct McEwenCoefficients {
  static constexpr double c0 = 1.0;
  static constexpr double c1 = -0.019;
  static constexpr double c2 = 2.42e-4;
  static constexpr double c3 = -1.46e-6;
};

/// McEwen's limb-darkening parameter L(g); g in degrees (clamped to [0, 180]);
/// the cubic crosses 0 near g = 103 deg, beyond which L is clamped to 0
/// (Lambert), so that R never goes negative.
double CalcMcEwenL(double phase_deg);

struct HapkeParameters {
  double single_scattering_albedo = 0.25;  ///< w
  double opposition_amplitude = 1.0;       ///< B0
  double opposition_width = 0.06;          ///< h
  double asymmetry = -0.3;                 ///< Henyey-Greenstein b (< 0: back scattering)
};

struct PhotometryConfig {
  PhotometricModel model = PhotometricModel::kLunarLambert;
  /// Normal albedo (I/F at i = 30, e = 0, g = 30 deg) where no albedo map applies.
  double albedo = 0.12;
  /// Isotropic ambient/earthshine, as a fraction of the albedo.
  double ambient = 0.002;
  HapkeParameters hapke;
  /// Throws ConfigError naming the YAML key when out of range.
  void Validate() const;
};

/// The model's reflectance R(mu0, mu, g) (un-normalized); 0 when mu0 <= 0.
/// mu is clamped to >= 1e-3 (grazing view), phase angle g in radians.
double CalcReflectance(const PhotometryConfig& config, double mu0, double mu, double phase_rad);
/// R at the standard geometry (i = 30 deg, e = 0, g = 30 deg).
double CalcStandardReflectance(const PhotometryConfig& config);
/// R / R_standard: 1 at the standard geometry.
double CalcNormalizedReflectance(const PhotometryConfig& config, double mu0, double mu,
                                 double phase_rad);

/// I/F of a surface point (see the formula at the top). `normal`, `to_sun`,
/// `to_viewer` are unit vectors in one frame; `visibility` in [0, 1].
double CalcRadianceFactor(const PhotometryConfig& config, double albedo,
                          const Eigen::Vector3d& normal, const Eigen::Vector3d& to_sun,
                          const Eigen::Vector3d& to_viewer, double visibility);

/// CalcRadianceFactor with the standard reflectance computed once, for
/// per-pixel use; the same numbers, bit for bit.
class RadianceModel {
 public:
  explicit RadianceModel(const PhotometryConfig& config);
  double CalcRadianceFactor(double albedo, const Eigen::Vector3d& normal,
                            const Eigen::Vector3d& to_sun, const Eigen::Vector3d& to_viewer,
                            double visibility) const;

 private:
  PhotometryConfig config_;
  double standard_;
};

/// GLSL (core 4.5 / ES 3.2 compatible) text defining
///   float trnsimReflectance(int model, float mu0, float mu, float cos_g, vec4 hapke)
/// with hapke = (w, B0, h, b), mirroring CalcReflectance; the model ids are the
/// enum values. Generated from the constants above.
std::string PhotometryGlsl();

/// An albedo map on a regular grid of the landing frame L (east, north):
/// sample (i, j) sits at east = east0_m + i * spacing_m, north = north0_m +
/// j * spacing_m; values row-major (j * cols + i). Bilinear between samples,
/// clamped to the edge samples outside.
struct AlbedoMap {
  double east0_m = 0.0;
  double north0_m = 0.0;
  double spacing_m = 1.0;
  int cols = 0;
  int rows = 0;
  std::vector<float> values;

  bool empty() const { return values.empty(); }
  /// Bilinear value at (east, north) of L.
  double CalcAlbedo(double east_m, double north_m) const;
  /// Throws DataError on inconsistent sizes, non-finite or negative values.
  void Validate() const;
};

}  // namespace trnsim

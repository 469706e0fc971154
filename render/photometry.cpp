#include "render/photometry.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "core/frames.h"

namespace trnsim {

std::string PhotometricModelToString(PhotometricModel model) {
  switch (model) {
    case PhotometricModel::kLambert:
      return "lambert";
    case PhotometricModel::kLommelSeeliger:
      return "lommel_seeliger";
    case PhotometricModel::kLunarLambert:
      return "lunar_lambert";
    case PhotometricModel::kHapke:
      return "hapke";
  }
  return "unknown";
}

PhotometricModel StringToPhotometricModel(std::string_view name) {
  for (PhotometricModel m : {PhotometricModel::kLambert, PhotometricModel::kLommelSeeliger,
                             PhotometricModel::kLunarLambert, PhotometricModel::kHapke}) {
    if (PhotometricModelToString(m) == name) return m;
  }
  throw ConfigError("", 0, "photometry.model",
                    fmt::format("unknown photometric model '{}' (expected lambert, "
                                "lommel_seeliger, lunar_lambert or hapke)",
                                name));
}

double CalcMcEwenL(double phase_deg) {
  const double g = std::clamp(phase_deg, 0.0, 180.0);
  using C = McEwenCoefficients;
  // The cubic is a fit for the phase angles of observations; it crosses 0 near
  // g = 103 deg and would make R negative beyond, so L is clamped to [0, 1].
  return std::clamp(C::c0 + g * (C::c1 + g * (C::c2 + g * C::c3)), 0.0, 1.0);
}

void PhotometryConfig::Validate() const {
  auto fail = [](const char* key, const char* message) {
    throw ConfigError("", 0, std::string("photometry.") + key, message);
  };
  if (!(albedo >= 0.0 && albedo <= 1.0)) fail("albedo", "must be in [0, 1]");
  if (!(ambient >= 0.0 && ambient <= 1.0)) fail("ambient", "must be in [0, 1]");
  if (model == PhotometricModel::kHapke) {
    if (!(hapke.single_scattering_albedo > 0.0 && hapke.single_scattering_albedo < 1.0)) {
      fail("hapke.w", "the single-scattering albedo must be in (0, 1)");
    }
    if (!(hapke.opposition_amplitude >= 0.0)) {
      fail("hapke.b0", "the opposition amplitude must be >= 0");
    }
    if (!(hapke.opposition_width > 0.0)) {
      fail("hapke.h", "the opposition width must be > 0");
    }
    if (!(hapke.asymmetry > -1.0 && hapke.asymmetry < 1.0)) {
      fail("hapke.b", "the asymmetry must be in (-1, 1)");
    }
  }
}

namespace {
constexpr double kMinMu = 1e-3;

// A GLSL float literal that reads back as the double to float precision.
std::string GlslFloat(double v) { return fmt::format("{:.9e}", v); }

double HapkeH(double x, double w) { return (1.0 + 2.0 * x) / (1.0 + 2.0 * x * std::sqrt(1.0 - w)); }
}  // namespace

double CalcReflectance(const PhotometryConfig& config, double mu0, double mu, double phase_rad) {
  if (!(mu0 > 0.0)) return 0.0;
  mu0 = std::min(mu0, 1.0);
  mu = std::clamp(mu, kMinMu, 1.0);
  switch (config.model) {
    case PhotometricModel::kLambert:
      return mu0;
    case PhotometricModel::kLommelSeeliger:
      return mu0 / (mu0 + mu);
    case PhotometricModel::kLunarLambert: {
      const double L = CalcMcEwenL(phase_rad * kRadToDeg);
      return mu0 * ((1.0 - L) + 2.0 * L / (mu0 + mu));
    }
    case PhotometricModel::kHapke: {
      const HapkeParameters& p = config.hapke;
      const double w = p.single_scattering_albedo;
      const double g = std::clamp(phase_rad, 0.0, kPi);
      const double B = p.opposition_amplitude / (1.0 + std::tan(0.5 * g) / p.opposition_width);
      const double b = p.asymmetry;
      // Henyey-Greenstein with the phase angle g (scattering angle pi - g).
      const double P = (1.0 - b * b) / std::pow(1.0 + 2.0 * b * std::cos(g) + b * b, 1.5);
      const double r = w / (4.0 * kPi) * mu0 / (mu0 + mu) *
                       ((1.0 + B) * P + HapkeH(mu0, w) * HapkeH(mu, w) - 1.0);
      return kPi * r;
    }
  }
  return 0.0;
}

double CalcStandardReflectance(const PhotometryConfig& config) {
  return CalcReflectance(config, std::cos(30.0 * kDegToRad), 1.0, 30.0 * kDegToRad);
}

double CalcNormalizedReflectance(const PhotometryConfig& config, double mu0, double mu,
                                 double phase_rad) {
  return CalcReflectance(config, mu0, mu, phase_rad) / CalcStandardReflectance(config);
}

RadianceModel::RadianceModel(const PhotometryConfig& config)
    : config_(config), standard_(CalcStandardReflectance(config)) {}

double RadianceModel::CalcRadianceFactor(double albedo, const Eigen::Vector3d& normal,
                                         const Eigen::Vector3d& to_sun,
                                         const Eigen::Vector3d& to_viewer,
                                         double visibility) const {
  const double mu0 = normal.dot(to_sun);
  const double mu = normal.dot(to_viewer);
  const double cos_g = std::clamp(to_sun.dot(to_viewer), -1.0, 1.0);
  const double direct =
      visibility > 0.0
          ? visibility * (CalcReflectance(config_, mu0, mu, std::acos(cos_g)) / standard_)
          : 0.0;
  return albedo * (direct + config_.ambient);
}

double CalcRadianceFactor(const PhotometryConfig& config, double albedo,
                          const Eigen::Vector3d& normal, const Eigen::Vector3d& to_sun,
                          const Eigen::Vector3d& to_viewer, double visibility) {
  return RadianceModel(config).CalcRadianceFactor(albedo, normal, to_sun, to_viewer, visibility);
}

std::string PhotometryGlsl() {
  using C = McEwenCoefficients;
  // %.17g of the shared constants: the GLSL literals are the C++ values.
  return fmt::format(R"GLSL(
const float kTrnsimPi = 3.14159265358979;
float trnsimMcEwenL(float g_deg) {{
  float g = clamp(g_deg, 0.0, 180.0);
  return clamp({} + g * ({} + g * ({} + g * {})), 0.0, 1.0);
}}
float trnsimHapkeH(float x, float w) {{ return (1.0 + 2.0 * x) / (1.0 + 2.0 * x * sqrt(1.0 - w)); }}
float trnsimReflectance(int model, float mu0, float mu, float cos_g, vec4 hapke) {{
  if (!(mu0 > 0.0)) return 0.0;
  mu0 = min(mu0, 1.0);
  mu = clamp(mu, {}, 1.0);
  float g = acos(clamp(cos_g, -1.0, 1.0));
  if (model == {}) return mu0;
  if (model == {}) return mu0 / (mu0 + mu);
  if (model == {}) {{
    float L = trnsimMcEwenL(degrees(g));
    return mu0 * ((1.0 - L) + 2.0 * L / (mu0 + mu));
  }}
  float w = hapke.x;
  float B = hapke.y / (1.0 + tan(0.5 * g) / hapke.z);
  float b = hapke.w;
  float P = (1.0 - b * b) / pow(1.0 + 2.0 * b * cos(g) + b * b, 1.5);
  float r = w / (4.0 * kTrnsimPi) * mu0 / (mu0 + mu) *
            ((1.0 + B) * P + trnsimHapkeH(mu0, w) * trnsimHapkeH(mu, w) - 1.0);
  return kTrnsimPi * r;
}}
)GLSL",
                     GlslFloat(C::c0), GlslFloat(C::c1), GlslFloat(C::c2), GlslFloat(C::c3),
                     GlslFloat(kMinMu), static_cast<int>(PhotometricModel::kLambert),
                     static_cast<int>(PhotometricModel::kLommelSeeliger),
                     static_cast<int>(PhotometricModel::kLunarLambert));
}

double AlbedoMap::CalcAlbedo(double east_m, double north_m) const {
  const double x = std::clamp((east_m - east0_m) / spacing_m, 0.0, cols - 1.0);
  const double y = std::clamp((north_m - north0_m) / spacing_m, 0.0, rows - 1.0);
  const int i0 = std::min(static_cast<int>(x), cols - 2);
  const int j0 = std::min(static_cast<int>(y), rows - 2);
  const double fx = x - i0, fy = y - j0;
  auto at = [&](int i, int j) {
    return static_cast<double>(values[static_cast<size_t>(j) * cols + i]);
  };
  return (1 - fy) * ((1 - fx) * at(i0, j0) + fx * at(i0 + 1, j0)) +
         fy * ((1 - fx) * at(i0, j0 + 1) + fx * at(i0 + 1, j0 + 1));
}

void AlbedoMap::Validate() const {
  if (cols < 2 || rows < 2) throw DataError("albedo map", "needs at least 2x2 samples");
  if (static_cast<size_t>(cols) * rows != values.size()) {
    throw DataError("albedo map", "values.size() != cols * rows");
  }
  if (!(spacing_m > 0.0)) throw DataError("albedo map", "spacing_m must be > 0");
  for (float v : values) {
    if (!(std::isfinite(v) && v >= 0.0f)) {
      throw DataError("albedo map", "values must be finite and >= 0");
    }
  }
}

}  // namespace trnsim

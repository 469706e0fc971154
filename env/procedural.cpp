#include "env/procedural.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "core/config.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/memory.h"
#include "core/rng.h"

namespace trnsim {

// ---------------------------------------------------------------- enums

std::string DegradationModelToString(DegradationModel m) {
  switch (m) {
    case DegradationModel::kNone:
      return "none";
    case DegradationModel::kUniform:
      return "uniform";
    case DegradationModel::kAge:
      return "age";
  }
  return "none";
}

DegradationModel StringToDegradationModel(std::string_view name) {
  if (name == "none") return DegradationModel::kNone;
  if (name == "uniform") return DegradationModel::kUniform;
  if (name == "age") return DegradationModel::kAge;
  throw std::invalid_argument("unknown degradation model '" + std::string(name) +
                              "' (expected none, uniform or age)");
}

std::string RockShapeToString(RockShape s) {
  return s == RockShape::kCone ? "cone" : "hemispheroid";
}

RockShape StringToRockShape(std::string_view name) {
  if (name == "hemispheroid") return RockShape::kHemispheroid;
  if (name == "cone") return RockShape::kCone;
  throw std::invalid_argument("unknown rock shape '" + std::string(name) +
                              "' (expected hemispheroid or cone)");
}

// ---------------------------------------------------------------- crater model

namespace {

double PIn(double r) { return -0.22881 + r * (0.22753 + r * (0.08312 - 0.03950 * r)); }
double POut(double r) { return 0.18825 + r * (-0.18705 + r * (0.01845 + 0.01506 * r)); }

// Rim height / depth (both follow D^1.01 with the same small-crater factor).
constexpr double kRimToDepth = 0.036 / 0.196;

// Fresh profile normalized by the depth (rim crest to floor).
double FreshNormalizedProfile(double r) {
  if (r <= 1.0) return kRimToDepth + (PIn(r) - PIn(1.0)) / (PIn(1.0) - PIn(0.0));
  if (r <= 1.5) return kRimToDepth * (POut(r) - POut(1.5)) / (POut(1.0) - POut(1.5));
  return 0.0;
}

// Degraded profiles g(r, tau) tabulated by implicit-Euler diffusion of the fresh
// profile (axisymmetric Laplacian, h = 0 at r = kRMax). Built once; pure
// function of these constants, so deterministic.
class CraterProfileTable {
 public:
  static constexpr int kLevels = 33;  // tau_l = 0.5 (l / 32)^2: fine steps near fresh
  static constexpr double kTauMax = 0.5;
  static constexpr double kRMax = 4.0;
  static constexpr int kNr = 801;  // dr = 0.005
  static constexpr int kSubsteps = 16;

  static const CraterProfileTable& Get() {
    static const CraterProfileTable table;
    return table;
  }

  double Eval(double r, double tau) const {
    if (r >= kRMax) return 0.0;
    const double ft = LevelOf(tau);
    const int l0 = std::min(static_cast<int>(ft), kLevels - 2);
    // Linear in tau between the two levels.
    const double wt = (std::clamp(tau, 0.0, kTauMax) - TauOf(l0)) / (TauOf(l0 + 1) - TauOf(l0));
    if (l0 == 0 && wt == 0.0) return FreshNormalizedProfile(r);  // exact fresh profile
    const double fr = r / dr_;
    const int i0 = std::min(static_cast<int>(fr), kNr - 2);
    const double wr = fr - i0;
    const auto& a = g_[l0];
    const auto& b = g_[l0 + 1];
    const double ga = a[i0] + wr * (a[i0 + 1] - a[i0]);
    const double gb = b[i0] + wr * (b[i0 + 1] - b[i0]);
    return ga + wt * (gb - ga);
  }
  /// The two levels and the weight between them for a tau (for EvalAt).
  void Locate(double tau, const double** a, const double** b, double* wt, bool* fresh) const {
    const double ft = LevelOf(tau);
    const int l0 = std::min(static_cast<int>(ft), kLevels - 2);
    *wt = (std::clamp(tau, 0.0, kTauMax) - TauOf(l0)) / (TauOf(l0 + 1) - TauOf(l0));
    *fresh = l0 == 0 && *wt == 0.0;
    *a = g_[l0].data();
    *b = g_[l0 + 1].data();
  }
  double dr() const { return dr_; }
  /// Radial fraction beyond which |g| < 1e-4 for any tau up to `tau`.
  double Extent(double tau) const {
    if (tau <= 0.0) return 1.5;
    const double ft = LevelOf(tau);
    const int l1 = std::min(static_cast<int>(std::ceil(ft)), kLevels - 1);
    double e = 1.5;
    for (int l = 0; l <= l1; ++l) e = std::max(e, extent_[l]);
    return e;
  }

 private:
  static double TauOf(int l) {
    const double f = static_cast<double>(l) / (kLevels - 1);
    return kTauMax * f * f;
  }
  static double LevelOf(double tau) {
    return std::sqrt(std::clamp(tau, 0.0, kTauMax) / kTauMax) * (kLevels - 1);
  }

  CraterProfileTable() : dr_(kRMax / (kNr - 1)) {
    std::vector<double> h(kNr), a(kNr), c(kNr), diag(kNr), cp(kNr), dp(kNr);
    for (int i = 0; i < kNr; ++i) h[i] = FreshNormalizedProfile(i * dr_);
    const double inv_dr2 = 1.0 / (dr_ * dr_);
    for (int i = 0; i < kNr; ++i) {
      if (i == 0) {
        a[i] = 0.0;
        c[i] = 4.0 * inv_dr2;  // 2-D Laplacian at the axis: 4 (h1 - h0) / dr^2
      } else {
        const double r = i * dr_;
        a[i] = (r - 0.5 * dr_) / r * inv_dr2;
        c[i] = (r + 0.5 * dr_) / r * inv_dr2;
      }
    }
    g_.resize(kLevels);
    extent_.resize(kLevels);
    g_[0] = h;
    for (int l = 1; l < kLevels; ++l) {
      const double dtau = (TauOf(l) - TauOf(l - 1)) / kSubsteps;
      for (int s = 0; s < kSubsteps; ++s) {
        // (1 + dtau (a + c)) h_i - dtau a h_{i-1} - dtau c h_{i+1} = h_i^old; h_{N-1} = 0.
        const int n = kNr - 1;  // unknowns 0..n-1
        for (int i = 0; i < n; ++i) diag[i] = 1.0 + dtau * (a[i] + c[i]);
        cp[0] = -dtau * c[0] / diag[0];
        dp[0] = h[0] / diag[0];
        for (int i = 1; i < n; ++i) {
          const double lo = -dtau * a[i];
          const double m = diag[i] - lo * cp[i - 1];
          cp[i] = (i + 1 < n) ? -dtau * c[i] / m : 0.0;
          dp[i] = (h[i] - lo * dp[i - 1]) / m;
        }
        h[n - 1] = dp[n - 1];
        for (int i = n - 2; i >= 0; --i) h[i] = dp[i] - cp[i] * h[i + 1];
        h[n] = 0.0;
      }
      g_[l] = h;
    }
    for (int l = 0; l < kLevels; ++l) {
      double e = 1.5;
      for (int i = kNr - 1; i >= 0; --i) {
        if (std::abs(g_[l][i]) > 1e-4) {
          e = std::max(e, std::min(kRMax, (i + 1) * dr_));
          break;
        }
      }
      extent_[l] = e;
    }
  }

  double dr_;
  std::vector<std::vector<double>> g_;
  std::vector<double> extent_;
};

}  // namespace

double CalcCraterDepthRatio(double D) {
  const double big = 0.196 * std::pow(400.0, 0.01);
  if (D <= 40.0) return 0.1;
  if (D >= 400.0) return 0.196 * std::pow(D, 0.01);
  const double t = std::log(D / 40.0) / std::log(10.0);
  return 0.1 + t * (big - 0.1);
}

double CalcCraterDepth(double D) { return CalcCraterDepthRatio(D) * D; }

double CalcCraterRimHeight(double D) {
  // Same small-crater factor as the depth: rim / depth = 0.036 / 0.196.
  return kRimToDepth * CalcCraterDepth(D);
}

double CalcCraterProfileNormalized(double r, double tau) {
  return CraterProfileTable::Get().Eval(r, tau);
}

double CalcCraterExtent(double tau) { return CraterProfileTable::Get().Extent(tau); }

CraterProfileLookup::CraterProfileLookup(double tau) {
  const auto& t = CraterProfileTable::Get();
  t.Locate(tau, &a_, &b_, &wt_, &fresh_);
  dr_ = t.dr();
}

double CraterProfileLookup::operator()(double r) const {
  constexpr int kNr = CraterProfileTable::kNr;
  if (r >= CraterProfileTable::kRMax) return 0.0;
  if (fresh_) return FreshNormalizedProfile(r);
  const double fr = r / dr_;  // as Eval, for the same bits
  const int i0 = std::min(static_cast<int>(fr), kNr - 2);
  const double wr = fr - i0;
  const double ga = a_[i0] + wr * (a_[i0 + 1] - a_[i0]);
  const double gb = b_[i0] + wr * (b_[i0 + 1] - b_[i0]);
  return ga + wt_ * (gb - ga);
}

double CalcCraterProfile(const Crater& crater, double r) {
  return crater.depth_m * CraterProfileTable::Get().Eval(r, crater.tau);
}

double CalcExpectedCraterDensity(const CraterConfig& cfg, double lo, double hi) {
  if (hi <= lo) return 0.0;
  return cfg.sfd_k * (std::pow(lo, -cfg.sfd_exponent) - std::pow(hi, -cfg.sfd_exponent));
}

double CalcRockQ(double k) { return 1.79 + 0.152 / k; }

double CalcCraterTau(const CraterConfig& c, double diameter_m, double v) {
  const double R = 0.5 * diameter_m;
  switch (c.degradation) {
    case DegradationModel::kNone:
      return 0.0;
    case DegradationModel::kUniform:
      return v * c.tau_max;
    case DegradationModel::kAge:
      return std::min(c.tau_max, v * c.kappa_t_m2 / (R * R));
  }
  return 0.0;
}

double DrawRockDiameter(Rng* rng, double d_min, double d_max, double q) {
  // n(D) ~ exp(-q D) / D^2: propose from D^-2 on [d_min, d_max], accept with
  // probability exp(-q (D - d_min)).
  for (;;) {
    const double u = rng->Uniform();
    const double D = 1.0 / (1.0 / d_min - u * (1.0 / d_min - 1.0 / d_max));
    if (rng->Uniform() < std::exp(-q * (D - d_min))) return D;
  }
}

double CalcExpectedRockDensity(double k, double lo, double hi) {
  if (!(k > 0) || hi <= lo) return 0.0;
  const double q = CalcRockQ(k);
  // n(D) = -F'(D) / (pi D^2 / 4) = 4 k q exp(-q D) / (pi D^2); integrate in s = ln D.
  const int n = 2000;
  const double s0 = std::log(lo), s1 = std::log(hi), ds = (s1 - s0) / n;
  auto f = [&](double s) {
    const double D = std::exp(s);
    return 4.0 * k * q * std::exp(-q * D) / (kPi * D);
  };
  double sum = f(s0) + f(s1);
  for (int i = 1; i < n; ++i) sum += f(s0 + i * ds) * (i % 2 ? 4.0 : 2.0);
  return sum * ds / 3.0;
}

double CalcExpectedRockAreaFraction(double k, double lo, double hi) {
  if (!(k > 0) || hi <= lo) return 0.0;
  const double q = CalcRockQ(k);
  return k * (std::exp(-q * lo) - std::exp(-q * hi));
}

// ---------------------------------------------------------------- config

void ProceduralTerrainConfig::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("procedural terrain: " + m); };
  if (std::abs(site_lat_rad) > 85.0 * kDegToRad) fail("|site latitude| must be <= 85 deg");
  if (!(resolution_m > 0) || !(size_east_m > 0) || !(size_north_m > 0)) {
    fail("size and resolution must be positive");
  }
  const double cells = (size_east_m / resolution_m) * (size_north_m / resolution_m);
  if (cells > 1.0e8) fail("grid too large (more than 1e8 cells)");
  if (size_east_m / resolution_m < 2 || size_north_m / resolution_m < 2) {
    fail("grid needs at least 2 x 2 cells");
  }
  if (craters.enabled) {
    if (craters.sfd_k < 0 || !(craters.sfd_exponent > 0)) fail("bad crater size-frequency law");
    if (craters.tau_max < 0 || craters.tau_max > CraterProfileTable::kTauMax) {
      fail("craters tau_max must be in [0, 0.5]");
    }
    for (const auto& c : craters.list) {
      if (!(c.diameter_m > 0) || c.tau < 0 || c.tau > CraterProfileTable::kTauMax) {
        fail("explicit crater needs diameter > 0 and tau in [0, 0.5]");
      }
    }
  }
  if (rocks.enabled && (rocks.k < 0 || !(rocks.height_ratio > 0))) fail("bad rock parameters");
  if (roughness.enabled && (!(roughness.hurst > 0) || roughness.hurst > 1 || roughness.rms_m < 0 ||
                            !(roughness.reference_scale_m > 0))) {
    fail("bad roughness parameters");
  }
}

void LoadProceduralFeatureConfigs(const ConfigNode& node, CraterConfig* craters, RockConfig* rocks,
                                  RoughnessConfig* roughness) {
  const ConfigNode cr = node.Child("craters");
  cr.Read("enabled", &craters->enabled);
  cr.Read("sfd_k", &craters->sfd_k);
  cr.CheckRange("sfd_k", craters->sfd_k, 0.0, 10.0);
  cr.Read("sfd_exponent", &craters->sfd_exponent);
  cr.CheckRange("sfd_exponent", craters->sfd_exponent, 0.0, 5.0, true);
  cr.Read("d_min_m", &craters->d_min_m);
  cr.CheckRange("d_min_m", craters->d_min_m, 0.0, 1e5);
  cr.Read("d_max_m", &craters->d_max_m);
  cr.CheckRange("d_max_m", craters->d_max_m, 0.0, 1e5, true);
  if (craters->d_min_m > 0 && craters->d_max_m <= craters->d_min_m) {
    cr.Fail("d_max_m", "must exceed d_min_m");
  }
  const ConfigNode deg = cr.Child("degradation");
  std::string model = DegradationModelToString(craters->degradation);
  deg.Read("model", &model);
  try {
    craters->degradation = StringToDegradationModel(model);
  } catch (const std::invalid_argument& e) {
    deg.Fail("model", e.what());
  }
  deg.Read("tau_max", &craters->tau_max);
  deg.CheckRange("tau_max", craters->tau_max, 0.0, 0.5);
  deg.Read("kappa_t_m2", &craters->kappa_t_m2);
  deg.CheckRange("kappa_t_m2", craters->kappa_t_m2, 0.0, 1e12);
  deg.Finish();
  for (const ConfigNode& c : cr.Sequence("list")) {
    CraterSpec s;
    c.ReadRequired("diameter_m", &s.diameter_m);
    c.CheckRange("diameter_m", s.diameter_m, 0.0, 1e5, true);
    c.Read("x_m", &s.x_m);
    c.Read("y_m", &s.y_m);
    c.Read("tau", &s.tau);
    c.CheckRange("tau", s.tau, 0.0, 0.5);
    c.Finish();
    craters->list.push_back(s);
  }
  cr.Finish();

  const ConfigNode ro = node.Child("rocks");
  ro.Read("enabled", &rocks->enabled);
  ro.Read("k", &rocks->k);
  ro.CheckRange("k", rocks->k, 0.0, 0.5);
  ro.Read("d_min_m", &rocks->d_min_m);
  ro.CheckRange("d_min_m", rocks->d_min_m, 0.0, 100.0);
  ro.Read("d_max_m", &rocks->d_max_m);
  ro.CheckRange("d_max_m", rocks->d_max_m, 0.0, 100.0, true);
  if (rocks->d_min_m > 0 && rocks->d_max_m <= rocks->d_min_m) {
    ro.Fail("d_max_m", "must exceed d_min_m");
  }
  ro.Read("height_ratio", &rocks->height_ratio);
  ro.CheckRange("height_ratio", rocks->height_ratio, 0.0, 2.0, true);
  std::string shape = RockShapeToString(rocks->shape);
  ro.Read("shape", &shape);
  try {
    rocks->shape = StringToRockShape(shape);
  } catch (const std::invalid_argument& e) {
    ro.Fail("shape", e.what());
  }
  ro.Finish();

  const ConfigNode rg = node.Child("roughness");
  rg.Read("enabled", &roughness->enabled);
  rg.Read("hurst", &roughness->hurst);
  rg.CheckRange("hurst", roughness->hurst, 0.0, 1.0, true);
  rg.Read("rms_m", &roughness->rms_m);
  rg.CheckRange("rms_m", roughness->rms_m, 0.0, 1e4);
  rg.Read("reference_scale_m", &roughness->reference_scale_m);
  rg.CheckRange("reference_scale_m", roughness->reference_scale_m, 0.0, 1e6, true);
  rg.Read("min_wavelength_m", &roughness->min_wavelength_m);
  rg.CheckRange("min_wavelength_m", roughness->min_wavelength_m, 0.0, 1e6);
  rg.Finish();
}

ProceduralTerrainConfig LoadProceduralTerrainConfig(const ConfigNode& node) {
  ProceduralTerrainConfig cfg;
  node.ReadDegrees("site_lat_deg", &cfg.site_lat_rad);
  node.CheckRange("site_lat_deg", cfg.site_lat_rad * kRadToDeg, -85.0, 85.0);
  node.ReadDegrees("site_lon_deg", &cfg.site_lon_rad);
  node.CheckRange("site_lon_deg", cfg.site_lon_rad * kRadToDeg, -360.0, 360.0);
  Eigen::Vector2d size(cfg.size_east_m, cfg.size_north_m);
  node.Read("size_m", &size);
  if (!(size.x() > 0) || !(size.y() > 0) || size.maxCoeff() > 2.0e5) {
    node.Fail("size_m", "both sizes must be in (0, 200000] m");
  }
  cfg.size_east_m = size.x();
  cfg.size_north_m = size.y();
  node.Read("resolution_m", &cfg.resolution_m);
  node.CheckRange("resolution_m", cfg.resolution_m, 1e-3, 1e4);
  const double cells = (cfg.size_east_m / cfg.resolution_m) * (cfg.size_north_m / cfg.resolution_m);
  if (cells > 1.0e8) {
    node.Fail("resolution_m",
              fmt::format("grid too large: {:.3g} cells would need {} (float32 heights); at most "
                          "1e8 cells",
                          cells, FormatBytes(4.0 * cells)));
  }
  {
    const std::string too_big =
        CheckMemoryBudget(4.0 * cells, fmt::format("{:.3g} cells of float32 heights", cells));
    if (!too_big.empty()) node.Fail("resolution_m", "the grid " + too_big);
  }
  if (size.minCoeff() < 2 * cfg.resolution_m) {
    node.Fail("resolution_m", "the grid needs at least 2 x 2 cells");
  }
  node.Read("base_height_m", &cfg.base_height_m);
  node.CheckRange("base_height_m", cfg.base_height_m, -2.0e4, 2.0e4);
  node.Read("seed", &cfg.seed);

  LoadProceduralFeatureConfigs(node, &cfg.craters, &cfg.rocks, &cfg.roughness);

  node.Finish();
  return cfg;
}

ProceduralTerrainConfig LoadProceduralTerrainConfigFile(const std::filesystem::path& path) {
  return LoadProceduralTerrainConfig(ConfigNode::LoadFile(path));
}

// ---------------------------------------------------------------- noise

namespace {

inline uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

struct Gradients {
  std::array<double, 16> gx{}, gy{};
  Gradients() {
    for (int k = 0; k < 16; ++k) {
      const double a = 2.0 * kPi * (k + 0.5) / 16.0;
      gx[k] = std::cos(a);
      gy[k] = std::sin(a);
    }
  }
};
const Gradients& Grad() {
  static const Gradients g;
  return g;
}

inline double Fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

// 2-D gradient noise (Perlin's construction with a hashed lattice, quintic fade).
// Written here (no noise library among the project's dependencies); the hash is
// a SplitMix64 finalizer so it is identical on every platform.
double GradientNoise(uint64_t seed, double x, double y) {
  const Gradients& G = Grad();
  const double fx0 = std::floor(x), fy0 = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx0), iy = static_cast<int64_t>(fy0);
  const double fx = x - fx0, fy = y - fy0;
  auto dot = [&](int64_t i, int64_t j, double dx, double dy) {
    const uint64_t h = Mix64(seed ^ (static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ULL) ^
                             (static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL));
    const int k = static_cast<int>(h >> 60);
    return G.gx[k] * dx + G.gy[k] * dy;
  };
  const double n00 = dot(ix, iy, fx, fy);
  const double n10 = dot(ix + 1, iy, fx - 1.0, fy);
  const double n01 = dot(ix, iy + 1, fx, fy - 1.0);
  const double n11 = dot(ix + 1, iy + 1, fx - 1.0, fy - 1.0);
  const double u = Fade(fx), v = Fade(fy);
  const double nx0 = n00 + u * (n10 - n00);
  const double nx1 = n01 + u * (n11 - n01);
  return nx0 + v * (nx1 - nx0);
}

// RMS of GradientNoise over the plane, estimated once on a fixed dense sample
// (deterministic; about 0.18).
double GradientNoiseRms() {
  static const double rms = [] {
    double sum = 0.0, sum2 = 0.0;
    const int n = 1024;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double v = GradientNoise(0x1234567ULL, 0.1371 + i * 0.2503, 0.7193 + j * 0.2497);
        sum += v;
        sum2 += v * v;
      }
    }
    const double m = sum / (n * n);
    return std::sqrt(sum2 / (n * n) - m * m);
  }();
  return rms;
}

}  // namespace

double CalcGradientNoise(uint64_t seed, double x, double y) { return GradientNoise(seed, x, y); }

void CalcGradientNoiseRow(uint64_t seed, const double* x, const double* y, int n, double* out) {
  // GradientNoise point by point, keeping the lattice cell's four gradients
  // while the points stay in it, and flooring without libm (exact for
  // |x| < 2^63): the same arithmetic, so the same bits.
  const Gradients& G = Grad();
  bool valid = false;
  int64_t cx = 0, cy = 0;
  int k[4] = {0, 0, 0, 0};
  auto grad = [&](int64_t i, int64_t j) {
    const uint64_t h = Mix64(seed ^ (static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ULL) ^
                             (static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL));
    return static_cast<int>(h >> 60);
  };
  for (int p = 0; p < n; ++p) {
    int64_t ix = static_cast<int64_t>(x[p]), iy = static_cast<int64_t>(y[p]);
    if (x[p] < static_cast<double>(ix)) --ix;
    if (y[p] < static_cast<double>(iy)) --iy;
    if (!valid || ix != cx || iy != cy) {
      k[0] = grad(ix, iy);
      k[1] = grad(ix + 1, iy);
      k[2] = grad(ix, iy + 1);
      k[3] = grad(ix + 1, iy + 1);
      cx = ix;
      cy = iy;
      valid = true;
    }
    const double fx = x[p] - static_cast<double>(ix), fy = y[p] - static_cast<double>(iy);
    const double n00 = G.gx[k[0]] * fx + G.gy[k[0]] * fy;
    const double n10 = G.gx[k[1]] * (fx - 1.0) + G.gy[k[1]] * fy;
    const double n01 = G.gx[k[2]] * fx + G.gy[k[2]] * (fy - 1.0);
    const double n11 = G.gx[k[3]] * (fx - 1.0) + G.gy[k[3]] * (fy - 1.0);
    const double u = Fade(fx), v = Fade(fy);
    const double nx0 = n00 + u * (n10 - n00);
    const double nx1 = n01 + u * (n11 - n01);
    out[p] = nx0 + v * (nx1 - nx0);
  }
}
double CalcGradientNoiseRms() { return GradientNoiseRms(); }

// ---------------------------------------------------------------- generation

namespace {

class Generator {
 public:
  Generator(const ProceduralTerrainConfig& cfg, const ProgressFn& progress)
      : cfg_(cfg), progress_(progress) {}

  ProceduralTerrain Run() {
    cfg_.Validate();
    const GeoGrid grid = MakeLocalGrid(cfg_.site_lat_rad, WrapLongitude(cfg_.site_lon_rad),
                                       cfg_.size_east_m, cfg_.size_north_m, cfg_.resolution_m);
    out_.raster = GeoRaster(grid, static_cast<float>(cfg_.base_height_m));
    out_.cell_m = cfg_.resolution_m;
    out_.x0_m = -0.5 * (grid.cols - 1) * cfg_.resolution_m;
    out_.y0_m = 0.5 * (grid.rows - 1) * cfg_.resolution_m;
    const RngStreams streams(cfg_.seed, 0);
    if (cfg_.craters.enabled) {
      Rng rng = streams.Stream("terrain.craters");
      DrawCraters(&rng);
      StampCraters();
    }
    if (cfg_.roughness.enabled && cfg_.roughness.rms_m > 0) {
      Rng rng = streams.Stream("terrain.roughness");
      AddRoughness(&rng);
    }
    if (cfg_.rocks.enabled && cfg_.rocks.k > 0) {
      Rng rng = streams.Stream("terrain.rocks");
      DrawRocks(&rng);
      StampRocks();
    }
    out_.raster.Update();
    Report(1.0, "done");
    return std::move(out_);
  }

 private:
  void Report(double f, const std::string& stage) const {
    if (progress_) progress_(f, stage);
  }

  double HalfW() const { return 0.5 * cfg_.size_east_m; }
  double HalfH() const { return 0.5 * cfg_.size_north_m; }

  void DrawCraters(Rng* rng) {
    const CraterConfig& c = cfg_.craters;
    const double d_min = c.d_min_m > 0 ? c.d_min_m : 4.0 * cfg_.resolution_m;
    const double d_max = c.d_max_m;
    const auto& table = CraterProfileTable::Get();
    const double tau_cap = c.degradation == DegradationModel::kNone ? 0.0 : c.tau_max;
    const double ext = table.Extent(tau_cap);
    if (c.sfd_k > 0 && d_max > d_min) {
      // Octave bins in D, each drawn over the region grown by its largest footprint.
      for (double lo = d_min; lo < d_max; lo *= 2.0) {
        const double hi = std::min(2.0 * lo, d_max);
        const double margin = ext * 0.5 * hi;
        const double w = cfg_.size_east_m + 2 * margin, h = cfg_.size_north_m + 2 * margin;
        const double mean = CalcExpectedCraterDensity(c, lo, hi) * w * h;
        const int64_t n = rng->Poisson(mean);
        const double a = std::pow(lo, -c.sfd_exponent), b = std::pow(hi, -c.sfd_exponent);
        for (int64_t i = 0; i < n; ++i) {
          Crater cr;
          cr.x_m = rng->Uniform(-0.5 * w, 0.5 * w);
          cr.y_m = rng->Uniform(-0.5 * h, 0.5 * h);
          const double u = rng->Uniform();
          cr.diameter_m = std::pow(a - u * (a - b), -1.0 / c.sfd_exponent);
          cr.tau = CalcCraterTau(c, cr.diameter_m, rng->Uniform());
          cr.depth_m = CalcCraterDepth(cr.diameter_m);
          cr.rim_height_m = CalcCraterRimHeight(cr.diameter_m);
          out_.craters.push_back(cr);
        }
      }
    }
    for (const CraterSpec& s : c.list) {
      Crater cr;
      cr.x_m = s.x_m;
      cr.y_m = s.y_m;
      cr.diameter_m = s.diameter_m;
      cr.tau = s.tau;
      cr.depth_m = CalcCraterDepth(s.diameter_m);
      cr.rim_height_m = CalcCraterRimHeight(s.diameter_m);
      out_.craters.push_back(cr);
    }
    spdlog::info("procedural terrain: {} craters (D {:.3g}..{:.3g} m)", out_.craters.size(), d_min,
                 d_max);
  }

  // Index range of posts within [lo, hi] along one axis (x = x0 + i * cell).
  static void Range(double lo, double hi, double x0, double cell, int n, int* i0, int* i1) {
    *i0 = std::max(0, static_cast<int>(std::ceil((lo - x0) / cell)));
    *i1 = std::min(n - 1, static_cast<int>(std::floor((hi - x0) / cell)));
  }

  void StampCraters() {
    GeoRaster& ras = out_.raster;
    const auto& table = CraterProfileTable::Get();
    const double cell = cfg_.resolution_m;
    const size_t n = out_.craters.size();
    for (size_t k = 0; k < n; ++k) {
      const Crater& cr = out_.craters[k];
      const double R = 0.5 * cr.diameter_m;
      const double ext = table.Extent(cr.tau) * R;
      int c0, c1, r0, r1;
      Range(cr.x_m - ext, cr.x_m + ext, out_.x0_m, cell, ras.cols(), &c0, &c1);
      // Rows run south: y = y0 - r * cell, so r in [(y0 - (y + ext)) / cell, ...].
      Range(out_.y0_m - (cr.y_m + ext), out_.y0_m - (cr.y_m - ext), 0.0, cell, ras.rows(), &r0,
            &r1);
      if (c0 > c1 || r0 > r1) continue;
      const double inv_R = 1.0 / R;
      const double ext_r2 = (ext * inv_R) * (ext * inv_R);
      for (int r = r0; r <= r1; ++r) {
        const double dy = (out_.y0_m - r * cell - cr.y_m) * inv_R;
        float* row = &ras.mutable_data()[static_cast<size_t>(r) * ras.cols()];
        for (int c = c0; c <= c1; ++c) {
          const double dx = (out_.x0_m + c * cell - cr.x_m) * inv_R;
          const double q2 = dx * dx + dy * dy;
          if (q2 >= ext_r2) continue;
          row[c] += static_cast<float>(cr.depth_m * table.Eval(std::sqrt(q2), cr.tau));
        }
      }
      if ((k & 4095) == 4095) Report(0.4 * (k + 1) / n, "craters");
    }
  }

  void AddRoughness(Rng* rng) {
    const RoughnessConfig& rc = cfg_.roughness;
    const double lambda_min =
        rc.min_wavelength_m > 0 ? rc.min_wavelength_m : 2.0 * cfg_.resolution_m;
    struct Octave {
      double inv_lambda, amp, cos_t, sin_t, ox, oy;
      uint64_t seed;
    };
    std::vector<Octave> oct;
    double sum_a2 = 0.0;
    for (double lambda = rc.reference_scale_m; lambda >= lambda_min * (1 - 1e-12) || oct.empty();
         lambda *= 0.5) {
      Octave o;
      o.inv_lambda = 1.0 / lambda;
      o.amp = std::pow(lambda / rc.reference_scale_m, rc.hurst);
      const double th = rng->Uniform(0.0, 2.0 * kPi);
      o.cos_t = std::cos(th);
      o.sin_t = std::sin(th);
      o.ox = rng->Uniform(0.0, 1024.0);
      o.oy = rng->Uniform(0.0, 1024.0);
      o.seed = rng->NextU64();
      sum_a2 += o.amp * o.amp;
      oct.push_back(o);
      if (oct.size() >= 40) break;
    }
    const double scale = rc.rms_m / (GradientNoiseRms() * std::sqrt(sum_a2));
    for (auto& o : oct) o.amp *= scale;
    GeoRaster& ras = out_.raster;
    const double cell = cfg_.resolution_m;
    for (int r = 0; r < ras.rows(); ++r) {
      const double y = out_.y0_m - r * cell;
      float* row = &ras.mutable_data()[static_cast<size_t>(r) * ras.cols()];
      for (int c = 0; c < ras.cols(); ++c) {
        const double x = out_.x0_m + c * cell;
        double h = 0.0;
        for (const Octave& o : oct) {
          const double u = (o.cos_t * x - o.sin_t * y) * o.inv_lambda + o.ox;
          const double v = (o.sin_t * x + o.cos_t * y) * o.inv_lambda + o.oy;
          h += o.amp * GradientNoise(o.seed, u, v);
        }
        row[c] += static_cast<float>(h);
      }
      if ((r & 255) == 255) Report(0.4 + 0.4 * (r + 1) / ras.rows(), "roughness");
    }
    spdlog::info("procedural terrain: fBm with {} octaves ({:.3g}..{:.3g} m), H = {}", oct.size(),
                 rc.reference_scale_m, rc.reference_scale_m / std::pow(2.0, oct.size() - 1),
                 rc.hurst);
  }

  void DrawRocks(Rng* rng) {
    const RockConfig& rc = cfg_.rocks;
    const double d_min = rc.d_min_m > 0 ? rc.d_min_m : 2.0 * cfg_.resolution_m;
    const double d_max = rc.d_max_m;
    if (d_max <= d_min) return;
    const double q = CalcRockQ(rc.k);
    const double margin = 0.5 * d_max;
    const double w = cfg_.size_east_m + 2 * margin, h = cfg_.size_north_m + 2 * margin;
    const double mean = CalcExpectedRockDensity(rc.k, d_min, d_max) * w * h;
    const int64_t n = rng->Poisson(mean);
    out_.rocks.reserve(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      Rock rk;
      rk.x_m = rng->Uniform(-0.5 * w, 0.5 * w);
      rk.y_m = rng->Uniform(-0.5 * h, 0.5 * h);
      const double D = DrawRockDiameter(rng, d_min, d_max, q);
      rk.diameter_m = D;
      rk.height_m = rc.height_ratio * D;
      out_.rocks.push_back(rk);
    }
    spdlog::info("procedural terrain: {} rocks (D {:.3g}..{:.3g} m, k = {})", out_.rocks.size(),
                 d_min, d_max, rc.k);
  }

  void StampRocks() {
    GeoRaster& ras = out_.raster;
    const double cell = cfg_.resolution_m;
    std::vector<float> bump(ras.data().size(), 0.0f);
    const bool cone = cfg_.rocks.shape == RockShape::kCone;
    for (const Rock& rk : out_.rocks) {
      const double R = 0.5 * rk.diameter_m;
      int c0, c1, r0, r1;
      Range(rk.x_m - R, rk.x_m + R, out_.x0_m, cell, ras.cols(), &c0, &c1);
      Range(out_.y0_m - (rk.y_m + R), out_.y0_m - (rk.y_m - R), 0.0, cell, ras.rows(), &r0, &r1);
      for (int r = r0; r <= r1; ++r) {
        const double dy = (out_.y0_m - r * cell - rk.y_m) / R;
        for (int c = c0; c <= c1; ++c) {
          const double dx = (out_.x0_m + c * cell - rk.x_m) / R;
          const double q2 = dx * dx + dy * dy;
          if (q2 >= 1.0) continue;
          const double b =
              cone ? rk.height_m * (1.0 - std::sqrt(q2)) : rk.height_m * std::sqrt(1.0 - q2);
          float& dst = bump[static_cast<size_t>(r) * ras.cols() + c];
          dst = std::max(dst, static_cast<float>(b));
        }
      }
    }
    std::vector<float>& d = ras.mutable_data();
    for (size_t i = 0; i < d.size(); ++i) d[i] += bump[i];
    Report(0.95, "rocks");
  }

  ProceduralTerrainConfig cfg_;
  const ProgressFn& progress_;
  ProceduralTerrain out_;
};

}  // namespace

ProceduralTerrain GenerateProceduralTerrain(const ProceduralTerrainConfig& config,
                                            const ProgressFn& progress) {
  return Generator(config, progress).Run();
}

std::unique_ptr<RasterTerrain> MakeProceduralTerrainSource(const ProceduralTerrainConfig& config,
                                                           Interpolation interp,
                                                           const ProgressFn& progress) {
  ProceduralTerrain t = GenerateProceduralTerrain(config, progress);
  char buf[160];
  std::snprintf(
      buf, sizeof buf, "procedural %.0f x %.0f m at %.3g m around (%.4f, %.4f) deg, seed %llu",
      config.size_east_m, config.size_north_m, config.resolution_m, config.site_lat_rad * kRadToDeg,
      config.site_lon_rad * kRadToDeg, static_cast<unsigned long long>(config.seed));
  return std::make_unique<RasterTerrain>(std::move(t.raster), ReferenceSurface::None(), interp,
                                         buf);
}

}  // namespace trnsim

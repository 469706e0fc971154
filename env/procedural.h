#pragma once
// Procedural lunar terrain for a region around a site: craters from a
// size-frequency distribution with fresh profiles and diffusive degradation,
// rocks (Golombek-Rapp), and fractal (fBm) roughness, all seeded.
//
// Geometry. The region is a regular lat/lon grid (MakeLocalGrid) centred on the
// site; features are laid out in the site's local equirectangular plane
//   x = (lon - lon0) N cos(lat0)  (east),   y = (lat - lat0) M  (north)
// (N, M the ellipsoid's radii of curvature at lat0), which is metrically exact
// at the site and off by < |tan lat0| * half-size / R elsewhere (0.06 % for a
// 20 km region at 10 deg latitude). Heights are above the simulation's
// ellipsoid, plus `base_height_m`:
//   h = base + sum(craters) + fBm + max(rock bumps).
//
// Craters. Diameters follow a cumulative power law N(>D) = k D^-b per m^2
// (default: Trask's equilibrium k = 10^-1.1, b = 2), truncated to
// [d_min, d_max]; their number is Poisson. Each crater is stamped additively
// over its footprint only. Fresh profile (Fassett & Thomson 2014, r = radial
// fraction of the radius R = D/2), rescaled so that the rim stands rim_height
// above the surroundings and the floor lies `depth` below the rim crest:
//   inside  P_in(r)  = -0.22881 + 0.22753 r + 0.08312 r^2 - 0.03950 r^3
//   outside P_out(r) =  0.18825 - 0.18705 r + 0.01845 r^2 + 0.01506 r^3, r <= 1.5
//   h(r <= 1) = rim + depth * (P_in(r) - P_in(1)) / (P_in(1) - P_in(0))
//   h(1 < r <= 1.5) = rim * (P_out(r) - P_out(1.5)) / (P_out(1) - P_out(1.5)),  0 beyond
// Depth (rim crest to floor) and rim height follow Pike's fresh simple craters
// with D in metres (REFERENCE.md): depth = 0.196 D^1.01 f(D), rim = 0.036 D^1.01 f(D),
// where f rescales to the small-crater trend: d/D = 0.1 for D <= 40 m,
// 0.196 D^0.01 (= 0.208) for D >= 400 m, linear in log D between.
//
// Degradation. Each crater gets a diffusion "age" tau (dimensionless: kappa t
// / R^2) and its profile is the fresh profile diffused for tau under the 2-D
// axisymmetric diffusion equation dh/dt = kappa lap(h) (topographic diffusion,
// as Fassett & Thomson 2014 model crater degradation): depth and rim decrease,
// the rim widens and the crater fills in (tau = 0.01 / 0.05 / 0.2 leave about
// 78 / 49 / 16 % of the fresh depth). Profiles are tabulated once for 33 levels
// tau_l = 0.5 (l/32)^2 on r in [0, 4] (implicit Euler, h = 0 at r = 4,
// deterministic) and interpolated linearly in r and tau. Distributions: none (all fresh), uniform
// (tau ~ U(0, tau_max)) or age (tau = U(0, 1) * kappa_t_m2 / R^2, capped at tau_max: small craters
// degrade faster, as on the Moon).
//
// Rocks. Golombek-Rapp cumulative fractional area F(D) = k exp(-q D),
// q = 1.79 + 0.152 / k: the number density is n(D) = -F'(D) / (pi D^2 / 4)
// per m^2 per m, drawn (Poisson count, rejection sampling) for D in
// [d_min, d_max] (d_min defaults to 2 grid cells). Each rock is a hemispheroid
// (or cone) of diameter D and height height_ratio * D set on the ground; where
// rocks overlap the taller bump wins.
//
// Roughness. Fractional Brownian motion from octaves of 2-D gradient noise:
// wavelengths lambda_i = reference_scale_m / 2^i down to min_wavelength_m
// (default 2 grid cells), amplitudes proportional to lambda_i^H (H = Hurst
// exponent, so the RMS height difference grows as lag^H), scaled so that the
// RMS height of the whole fBm field is rms_m. Each octave is rotated and
// offset by seeded amounts to hide the lattice.
//
// Random streams: RngStreams(seed, 0).Stream("terrain.craters"), ".rocks",
// ".roughness" (core/rng.h). The output bytes depend only on the config.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "env/geo_raster.h"

namespace trnsim {

class ConfigNode;
class Rng;  // core/rng.h

enum class DegradationModel { kNone, kUniform, kAge };
std::string DegradationModelToString(DegradationModel m);
/// Throws std::invalid_argument for an unknown name.
DegradationModel StringToDegradationModel(std::string_view name);

enum class RockShape { kHemispheroid, kCone };
std::string RockShapeToString(RockShape s);
RockShape StringToRockShape(std::string_view name);

/// One crater placed explicitly (in the site's local plane).
struct CraterSpec {
  double x_m = 0.0;
  double y_m = 0.0;
  double diameter_m = 100.0;
  double tau = 0.0;  // degradation (0 = fresh)
};

struct CraterConfig {
  bool enabled = true;
  double sfd_k = 0.079432823472428;  // 10^-1.1, N(>D) = k D^-b per m^2 (D in m)
  double sfd_exponent = 2.0;         // b
  double d_min_m = 0.0;              // 0: 4 grid cells
  double d_max_m = 500.0;
  DegradationModel degradation = DegradationModel::kUniform;
  double tau_max = 0.05;         // cap (and the upper end of "uniform"), <= 0.5
  double kappa_t_m2 = 2500.0;    // "age" model: diffusivity x age [m^2]
  std::vector<CraterSpec> list;  // explicit craters, added to the random ones
};

struct RockConfig {
  bool enabled = true;
  double k = 0.05;       // Golombek-Rapp total fractional area
  double d_min_m = 0.0;  // 0: 2 grid cells
  double d_max_m = 4.0;
  double height_ratio = 0.5;  // height / diameter
  RockShape shape = RockShape::kHemispheroid;
};

struct RoughnessConfig {
  bool enabled = true;
  double hurst = 0.8;
  double rms_m = 0.5;                // RMS height of the fBm field
  double reference_scale_m = 100.0;  // longest wavelength
  double min_wavelength_m = 0.0;     // 0: 2 grid cells
};

struct ProceduralTerrainConfig {
  double site_lat_rad = 0.0;
  double site_lon_rad = 0.0;
  double size_east_m = 2000.0;
  double size_north_m = 2000.0;
  double resolution_m = 1.0;
  double base_height_m = 0.0;
  uint64_t seed = 1;
  CraterConfig craters;
  RockConfig rocks;
  RoughnessConfig roughness;

  /// Throws std::invalid_argument for inconsistent values
  /// (the YAML loader checks ranges and names the key first).
  void Validate() const;
};

/// Reads a ProceduralTerrainConfig from a mapping (keys: site_lat_deg,
/// site_lon_deg, size_m [east, north], resolution_m, base_height_m, seed,
/// craters{...}, rocks{...}, roughness{...}); calls Finish() on every mapping.
ProceduralTerrainConfig LoadProceduralTerrainConfig(const ConfigNode& node);
/// Reads the `craters`, `rocks` and `roughness` mappings of `node` (each
/// optional) into the given configs, checking ranges and naming the key.
void LoadProceduralFeatureConfigs(const ConfigNode& node, CraterConfig* craters, RockConfig* rocks,
                                  RoughnessConfig* roughness);
/// Reads the file's top-level mapping as a ProceduralTerrainConfig.
ProceduralTerrainConfig LoadProceduralTerrainConfigFile(const std::filesystem::path& path);

/// A generated crater (local plane coordinates).
struct Crater {
  double x_m = 0.0;
  double y_m = 0.0;
  double diameter_m = 0.0;
  double depth_m = 0.0;       // fresh depth, rim crest to floor
  double rim_height_m = 0.0;  // fresh rim height above the surroundings
  double tau = 0.0;
};

struct Rock {
  double x_m = 0.0;
  double y_m = 0.0;
  double diameter_m = 0.0;
  double height_m = 0.0;
};

struct ProceduralTerrain {
  GeoRaster raster;             // heights above the simulation ellipsoid
  std::vector<Crater> craters;  // every crater drawn (centres may lie outside the grid)
  std::vector<Rock> rocks;
  double x0_m = 0.0;    // local-plane x of column 0
  double y0_m = 0.0;    // local-plane y of row 0 (north)
  double cell_m = 0.0;  // = resolution_m
};

/// Progress: fraction done in [0, 1] and the stage name.
using ProgressFn = std::function<void(double fraction, const std::string& stage)>;

/// Generates the terrain in memory. Deterministic: the same config gives the
/// same bytes. Throws std::invalid_argument for an invalid config.
ProceduralTerrain GenerateProceduralTerrain(const ProceduralTerrainConfig& config,
                                            const ProgressFn& progress = {});
/// The same, wrapped as a TerrainSource (bilinear by default).
std::unique_ptr<RasterTerrain> MakeProceduralTerrainSource(
    const ProceduralTerrainConfig& config, Interpolation interp = Interpolation::kBilinear,
    const ProgressFn& progress = {});

// ---- the crater and rock models (exposed for tests and documentation) ----

/// Fresh depth (rim crest to floor) [m] of a crater of diameter D [m].
double CalcCraterDepth(double diameter_m);
/// Fresh rim height above the surroundings [m].
double CalcCraterRimHeight(double diameter_m);
/// Depth/diameter of the small-crater trend (0.1 below 40 m, 0.196 D^0.01 above 400 m).
double CalcCraterDepthRatio(double diameter_m);
/// The profile normalised by the fresh depth, at radial fraction r and degradation tau.
double CalcCraterProfileNormalized(double r, double tau);
/// Radial fraction beyond which the profile of degradation up to tau is negligible
/// (|g| < 1e-4; 1.5 for a fresh crater, at most 4).
double CalcCraterExtent(double tau);
/// The normalised profile of one degradation tau, with the table lookup done
/// once: operator()(r) is CalcCraterProfileNormalized(r, tau) for posts of one crater.
class CraterProfileLookup {
 public:
  explicit CraterProfileLookup(double tau);
  double operator()(double r) const;

 private:
  const double* a_ = nullptr;
  const double* b_ = nullptr;
  double wt_ = 0.0, dr_ = 1.0;
  bool fresh_ = true;
};
/// 2-D gradient noise (hashed lattice, quintic fade) and its RMS over the plane.
double CalcGradientNoise(uint64_t seed, double x, double y);
double CalcGradientNoiseRms();
/// CalcGradientNoise at n points, bit for bit, faster for runs of nearby
/// points (the posts of a row): out[i] = noise(seed, x[i], y[i]).
void CalcGradientNoiseRow(uint64_t seed, const double* x, const double* y, int n, double* out);
/// Height [m] at radial fraction r = dist / R of a crater with degradation tau.
double CalcCraterProfile(const Crater& crater, double r);
/// Expected number of craters per m^2 with diameter in [d_lo, d_hi].
double CalcExpectedCraterDensity(const CraterConfig& cfg, double d_lo_m, double d_hi_m);
/// Degradation tau of a crater of diameter D under the config's model, from a
/// uniform variate v in [0, 1).
double CalcCraterTau(const CraterConfig& c, double diameter_m, double v);
/// A Golombek-Rapp rock diameter in [d_min, d_max] (rejection sampling).
double DrawRockDiameter(Rng* rng, double d_min, double d_max, double q);
/// Golombek-Rapp q for a given k.
double CalcRockQ(double k);
/// Expected rocks per m^2 with diameter in [d_lo, d_hi] (numerical integral).
double CalcExpectedRockDensity(double k, double d_lo_m, double d_hi_m);
/// Expected fractional area covered by rocks with diameter in [d_lo, d_hi]
/// = F(d_lo) - F(d_hi).
double CalcExpectedRockAreaFraction(double k, double d_lo_m, double d_hi_m);

}  // namespace trnsim

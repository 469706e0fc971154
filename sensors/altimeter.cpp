#include "sensors/altimeter.h"

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "env/moon.h"

namespace trnsim {

std::string AltimeterPointingToString(AltimeterPointing pointing) {
  switch (pointing) {
    case AltimeterPointing::kNadir:
      return "nadir";
    case AltimeterPointing::kBody:
      return "body";
  }
  return "nadir";
}

AltimeterPointing StringToAltimeterPointing(std::string_view name) {
  if (name == "nadir") return AltimeterPointing::kNadir;
  if (name == "body") return AltimeterPointing::kBody;
  throw ConfigError("", 0, "pointing",
                    "unknown pointing '" + std::string(name) + "'; expected 'nadir' or 'body'");
}

AltimeterConfig LoadAltimeterConfig(const ConfigNode& node) {
  AltimeterConfig c;
  node.Read("rate_hz", &c.rate_hz);
  node.Read("max_range_m", &c.max_range_m);
  node.Read("min_range_m", &c.min_range_m);
  node.Read("max_speed_mps", &c.max_speed_mps);
  node.Read("bias_sigma_m", &c.bias_sigma_m);
  node.Read("scale_factor_sigma", &c.scale_factor_sigma);
  node.Read("noise_fraction_sigma", &c.noise_fraction_sigma);
  node.Read("noise_floor_sigma_m", &c.noise_floor_sigma_m);
  std::string pointing = AltimeterPointingToString(c.pointing);
  node.Read("pointing", &pointing);
  node.Read("boresight_B", &c.boresight_B);
  node.CheckRange("rate_hz", c.rate_hz, 0.0, 1000.0, /*lo_open=*/true);
  node.CheckPositive("max_range_m", c.max_range_m);
  node.CheckRange("min_range_m", c.min_range_m, 0.0, c.max_range_m, false, /*hi_open=*/true);
  node.CheckPositive("max_speed_mps", c.max_speed_mps);
  node.CheckRange("bias_sigma_m", c.bias_sigma_m, 0.0, 1e3);
  node.CheckRange("scale_factor_sigma", c.scale_factor_sigma, 0.0, 0.5);
  node.CheckRange("noise_fraction_sigma", c.noise_fraction_sigma, 0.0, 0.5);
  node.CheckRange("noise_floor_sigma_m", c.noise_floor_sigma_m, 0.0, 1e3);
  try {
    c.pointing = StringToAltimeterPointing(pointing);
  } catch (const ConfigError& e) {
    node.Fail("pointing", e.message());
  }
  if (!c.boresight_B.allFinite() || !(c.boresight_B.norm() > 0.0)) {
    node.Fail("boresight_B", "boresight must be a finite, non-zero vector");
  }
  c.boresight_B.normalize();
  node.Finish();
  return c;
}

Altimeter::Altimeter(const AltimeterConfig& config, Rng rng) : config_(config), rng_(rng) {
  // Drawn once per instance (per run), in this order: bias, scale factor.
  bias_m_ = rng_.Normal(0.0, config_.bias_sigma_m);
  scale_factor_ = rng_.Normal(0.0, config_.scale_factor_sigma);
}

AltimeterSample Altimeter::CalcSample(const KinematicState& truth, const RayCaster& ray_caster,
                                      const TerrainSource& terrain) {
  AltimeterSample sample;
  sample.t = truth.t;
  // Per-sample noise, drawn whether or not the sample is valid so that the
  // stream stays aligned with time.
  const double p_noise = rng_.Normal(0.0, config_.noise_fraction_sigma);
  const double h_noise = rng_.Normal(0.0, config_.noise_floor_sigma_m);

  const Ellipsoid& ellipsoid = Ellipsoid::Moon();
  const Geodetic g = ellipsoid.CalcGeodetic(truth.p_MB_M);
  sample.truth_height_m = terrain.CalcHeightAboveTerrain(truth.p_MB_M);

  Ray ray;
  ray.origin_M = truth.p_MB_M;
  if (config_.pointing == AltimeterPointing::kBody) {
    ray.dir_M = (truth.R_MB * config_.boresight_B).normalized();
  } else {
    ray.dir_M = -ellipsoid.CalcNormal(g.lat_rad, g.lon_rad);
  }
  // Cast without a range limit so the truth range is known (for plots) even
  // outside the sensor's window; validity is decided below.
  ray.max_range_m = std::numeric_limits<double>::infinity();
  const RayHit hit = ray_caster.CastRay(ray);
  if (hit.hit) sample.truth_range_m = hit.range_m;

  const double h_truth = sample.truth_range_m;
  const double speed = truth.v_MB_M.norm();
  sample.valid = hit.hit && h_truth >= config_.min_range_m && h_truth <= config_.max_range_m &&
                 speed <= config_.max_speed_mps;
  if (sample.valid) {
    sample.measured_range_m =
        h_truth * (1.0 + scale_factor_) + (p_noise * h_truth + h_noise) + bias_m_;
  }
  return sample;
}

}  // namespace trnsim

#include "sensors/laser_altimeter.h"

#include <cmath>

#include "env/moon.h"

namespace trnsim {

LaserAltimeterConfig LoadLaserAltimeterConfig(const ConfigNode& node) {
  LaserAltimeterConfig c;
  node.Read("name", &c.name);
  node.Read("rate_hz", &c.rate_hz);
  node.CheckRange("rate_hz", c.rate_hz, 0.0, 10000.0, true);
  node.Read("min_range_m", &c.min_range_m);
  node.Read("max_range_m", &c.max_range_m);
  node.CheckPositive("max_range_m", c.max_range_m);
  node.CheckRange("min_range_m", c.min_range_m, 0.0, c.max_range_m, false, true);
  node.Read("range_noise_sigma_m", &c.range_noise_sigma_m);
  node.CheckRange("range_noise_sigma_m", c.range_noise_sigma_m, 0.0, 1e3);
  node.Read("range_noise_fraction", &c.range_noise_fraction);
  node.CheckRange("range_noise_fraction", c.range_noise_fraction, 0.0, 0.5);
  node.Read("range_bias_sigma_m", &c.range_bias_sigma_m);
  node.CheckRange("range_bias_sigma_m", c.range_bias_sigma_m, 0.0, 1e3);
  node.Read("dropout_probability", &c.dropout_probability);
  node.CheckRange("dropout_probability", c.dropout_probability, 0.0, 1.0, false, true);
  if (node.Has("beams")) c.beams_S = LoadBeams(node, "beams");
  if (node.Has("mounting")) c.mounting = LoadMountingConfig(node.Child("mounting"));
  node.Finish();
  return c;
}

LaserAltimeterConfig LoadLaserAltimeterConfigFile(const std::filesystem::path& path) {
  return LoadLaserAltimeterConfig(ConfigNode::LoadFile(path));
}

LaserAltimeter::LaserAltimeter(const LaserAltimeterConfig& config, Rng rng)
    : config_(config), rng_(rng) {
  for (size_t i = 0; i < config_.beams_S.size(); ++i) {
    bias_m_.push_back(rng_.Normal(0.0, config_.range_bias_sigma_m));
  }
}

LaserAltimeterSample LaserAltimeter::CalcSample(const BodyMotion& motion, const RayCaster& caster) {
  return CalcSampleAt(motion.CalcX_MB(0.0) * config_.mounting.X_BS(), motion.truth.t, caster);
}

LaserAltimeterSample LaserAltimeter::CalcSampleAt(const Pose& X_MS, SimTime t,
                                                  const RayCaster& caster) {
  LaserAltimeterSample s;
  s.t = t;
  const size_t n = config_.beams_S.size();
  std::vector<Ray> rays(n);
  for (size_t i = 0; i < n; ++i) {
    rays[i].origin_M = X_MS.translation();
    rays[i].dir_M = X_MS.linear() * config_.beams_S[i];
  }
  std::vector<RayHit> hits;
  caster.CastRays(rays, &hits);
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(X_MS.translation());
  const Eigen::Vector3d up = Ellipsoid::Moon().CalcNormal(g.lat_rad, g.lon_rad);
  double sum = 0.0;
  s.beams.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double noise = rng_.Normal();
    const double u = rng_.Uniform();
    LaserBeamSample& b = s.beams[i];
    if (hits[i].hit) b.truth_range_m = hits[i].range_m;
    const double r = b.truth_range_m;
    b.valid = hits[i].hit && r >= config_.min_range_m && r <= config_.max_range_m &&
              u >= config_.dropout_probability;
    if (!b.valid) continue;
    const double sigma = std::hypot(config_.range_noise_sigma_m, config_.range_noise_fraction * r);
    b.measured_range_m = r + bias_m_[i] + sigma * noise;
    b.measured_height_m = b.measured_range_m * std::max(0.0, -up.dot(rays[i].dir_M.normalized()));
    sum += b.measured_height_m;
    ++s.valid_beams;
  }
  if (s.valid_beams > 0) s.measured_height_m = sum / s.valid_beams;
  return s;
}

}  // namespace trnsim

#include "sensors/doppler_lidar.h"

#include <Eigen/Dense>

#include <cmath>

namespace trnsim {

std::vector<Eigen::Vector3d> DopplerLidarConfig::DefaultBeams() {
  const double off = 22.5 * kDegToRad;
  return {BeamDirectionS(0.0, off), BeamDirectionS(120.0 * kDegToRad, off),
          BeamDirectionS(240.0 * kDegToRad, off)};
}

DopplerLidarConfig LoadDopplerLidarConfig(const ConfigNode& node) {
  DopplerLidarConfig c;
  node.Read("name", &c.name);
  node.Read("rate_hz", &c.rate_hz);
  node.CheckRange("rate_hz", c.rate_hz, 0.0, 10000.0, true);
  node.Read("min_range_m", &c.min_range_m);
  node.Read("max_range_m", &c.max_range_m);
  node.CheckPositive("max_range_m", c.max_range_m);
  node.CheckRange("min_range_m", c.min_range_m, 0.0, c.max_range_m, false, true);
  node.Read("max_speed_mps", &c.max_speed_mps);
  node.CheckPositive("max_speed_mps", c.max_speed_mps);
  node.Read("range_noise_sigma_m", &c.range_noise_sigma_m);
  node.CheckRange("range_noise_sigma_m", c.range_noise_sigma_m, 0.0, 1e3);
  node.Read("range_bias_sigma_m", &c.range_bias_sigma_m);
  node.CheckRange("range_bias_sigma_m", c.range_bias_sigma_m, 0.0, 1e3);
  node.Read("velocity_noise_sigma_mps", &c.velocity_noise_sigma_mps);
  node.CheckRange("velocity_noise_sigma_mps", c.velocity_noise_sigma_mps, 0.0, 1e3);
  node.Read("velocity_bias_sigma_mps", &c.velocity_bias_sigma_mps);
  node.CheckRange("velocity_bias_sigma_mps", c.velocity_bias_sigma_mps, 0.0, 1e3);
  node.Read("dropout_probability", &c.dropout_probability);
  node.CheckRange("dropout_probability", c.dropout_probability, 0.0, 1.0, false, true);
  if (node.Has("beams")) {
    c.beams_S = LoadBeams(node, "beams");
    if (c.beams_S.size() < 3) node.Fail("beams", "a velocity solution needs at least 3 beams");
    Eigen::MatrixXd A(c.beams_S.size(), 3);
    for (size_t i = 0; i < c.beams_S.size(); ++i) A.row(i) = c.beams_S[i].transpose();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
    if (svd.singularValues()(2) < 1e-3) {
      node.Fail("beams", "beam directions do not span 3-D (velocity is unobservable)");
    }
  }
  if (node.Has("mounting")) c.mounting = LoadMountingConfig(node.Child("mounting"));
  node.Finish();
  return c;
}

DopplerLidarConfig LoadDopplerLidarConfigFile(const std::filesystem::path& path) {
  return LoadDopplerLidarConfig(ConfigNode::LoadFile(path));
}

DopplerLidar::DopplerLidar(const DopplerLidarConfig& config, Rng rng) : config_(config), rng_(rng) {
  for (size_t i = 0; i < config_.beams_S.size(); ++i) {
    velocity_bias_mps_.push_back(rng_.Normal(0.0, config_.velocity_bias_sigma_mps));
  }
  for (size_t i = 0; i < config_.beams_S.size(); ++i) {
    range_bias_m_.push_back(rng_.Normal(0.0, config_.range_bias_sigma_m));
  }
}

DopplerLidarSample DopplerLidar::CalcSample(const BodyMotion& motion, const RayCaster& caster) {
  DopplerLidarSample s;
  s.t = motion.truth.t;
  const Pose X_MS = motion.CalcX_MB(0.0) * config_.mounting.X_BS();
  const Eigen::Matrix3d R_MS = X_MS.linear();
  const Eigen::Vector3d v_MS_M = motion.CalcVelocityOfPoint(config_.mounting.p_BS_B, 0.0);
  s.truth_v_M = v_MS_M;
  s.truth_v_S = R_MS.transpose() * v_MS_M;
  const size_t n = config_.beams_S.size();
  std::vector<Ray> rays(n);
  for (size_t i = 0; i < n; ++i) {
    rays[i].origin_M = X_MS.translation();
    rays[i].dir_M = R_MS * config_.beams_S[i];
  }
  std::vector<RayHit> hits;
  caster.CastRays(rays, &hits);
  s.beams.resize(n);
  std::vector<int> used;
  for (size_t i = 0; i < n; ++i) {
    const double nv = rng_.Normal();
    const double nr = rng_.Normal();
    const double u = rng_.Uniform();
    DopplerBeamSample& b = s.beams[i];
    b.truth_los_mps = rays[i].dir_M.dot(v_MS_M);
    if (hits[i].hit) b.truth_range_m = hits[i].range_m;
    b.valid = hits[i].hit && b.truth_range_m >= config_.min_range_m &&
              b.truth_range_m <= config_.max_range_m &&
              std::abs(b.truth_los_mps) <= config_.max_speed_mps &&
              u >= config_.dropout_probability;
    if (!b.valid) continue;
    b.measured_los_mps =
        b.truth_los_mps + velocity_bias_mps_[i] + config_.velocity_noise_sigma_mps * nv;
    b.measured_range_m = b.truth_range_m + range_bias_m_[i] + config_.range_noise_sigma_m * nr;
    used.push_back(static_cast<int>(i));
  }
  if (used.size() >= 3) {
    Eigen::MatrixXd A(used.size(), 3);
    Eigen::VectorXd m(used.size());
    for (size_t k = 0; k < used.size(); ++k) {
      A.row(k) = config_.beams_S[used[k]].transpose();
      m[k] = s.beams[used[k]].measured_los_mps;
    }
    const Eigen::Matrix3d AtA = A.transpose() * A;
    // A^T A is symmetric positive semi-definite: its smallest eigenvalue
    // measures how well the valid beams span 3-D.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(AtA, Eigen::EigenvaluesOnly);
    if (eig.eigenvalues()(0) > 1e-9) {
      const Eigen::Matrix3d inv = AtA.inverse();
      s.measured_v_S = inv * (A.transpose() * m);
      s.measured_v_M = R_MS * s.measured_v_S;
      const double sv = config_.velocity_noise_sigma_mps;
      s.cov_v_S = sv * sv * inv;
      s.velocity_valid = true;
    }
  }
  return s;
}

}  // namespace trnsim

// Terrain-relative position fix (see trn/position_fix.h).

#include "trn/position_fix.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <vector>

#include "core/errors.h"
#include "core/output.h"

namespace trnsim::trn {

Eigen::Vector2d PinholeCamera::CalcNormalized(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d xd((px.x() - cx) / fx, (px.y() - cy) / fy);
  if (k1 == 0 && k2 == 0 && k3 == 0 && p1 == 0 && p2 == 0) return xd;
  auto distort = [&](const Eigen::Vector2d& x) {
    const double r2 = x.squaredNorm();
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    return Eigen::Vector2d(
        x.x() * radial + 2.0 * p1 * x.x() * x.y() + p2 * (r2 + 2.0 * x.x() * x.x()),
        x.y() * radial + p1 * (r2 + 2.0 * x.y() * x.y()) + 2.0 * p2 * x.x() * x.y());
  };
  Eigen::Vector2d x = xd;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector2d e = distort(x) - xd;
    if (e.norm() < 1e-14) break;
    // Numerical Jacobian (2x2), Newton step.
    Eigen::Matrix2d J;
    const double h = 1e-7;
    J.col(0) = (distort(x + Eigen::Vector2d(h, 0)) - distort(x)) / h;
    J.col(1) = (distort(x + Eigen::Vector2d(0, h)) - distort(x)) / h;
    x -= J.inverse() * e;
  }
  return x;
}

Eigen::Vector3d PinholeCamera::CalcRay_C(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d n = CalcNormalized(px);
  return Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
}

FrameSidecar ReadFrameSidecar(const std::filesystem::path& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadTextFile(path));
  } catch (const nlohmann::json::exception& e) {
    throw DataError(path, std::string("malformed JSON: ") + e.what());
  }
  FrameSidecar f;
  try {
    f.t_s = j.value("t_s", 0.0);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R(r, c) = j.at("X_MC").at("R").at(r).at(c).get<double>();
    }
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p(i) = j.at("X_MC").at("p_m").at(i).get<double>();
    f.X_MC.linear() = R;
    f.X_MC.translation() = p;
    const auto& K = j.at("intrinsics");
    f.camera.width = K.at("width").get<int>();
    f.camera.height = K.at("height").get<int>();
    f.camera.fx = K.at("fx").get<double>();
    f.camera.fy = K.at("fy").get<double>();
    f.camera.cx = K.at("cx").get<double>();
    f.camera.cy = K.at("cy").get<double>();
    if (K.contains("distortion")) {
      const auto& d = K.at("distortion");
      f.camera.k1 = d.value("k1", 0.0);
      f.camera.k2 = d.value("k2", 0.0);
      f.camera.k3 = d.value("k3", 0.0);
      f.camera.p1 = d.value("p1", 0.0);
      f.camera.p2 = d.value("p2", 0.0);
    }
    f.site_lat_rad = j.at("landing_frame").at("lat_deg").get<double>() * kDegToRad;
    f.site_lon_rad = j.at("landing_frame").at("lon_deg").get<double>() * kDegToRad;
  } catch (const nlohmann::json::exception& e) {
    throw DataError(path, std::string("missing or malformed key: ") + e.what());
  }
  const PinholeCamera& k = f.camera;
  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) && std::isfinite(k.fy) && k.width > 0 &&
        k.height > 0)) {
    throw DataError(path, fmt::format("bad intrinsics: width {}, height {}, fx {}, fy {} (each "
                                      "must be > 0)",
                                      k.width, k.height, k.fx, k.fy));
  }
  if (k.width > 65536 || k.height > 65536) {
    throw DataError(path, fmt::format("bad intrinsics: {} x {} pixels (at most 65536 a side)",
                                      k.width, k.height));
  }
  for (const double v : {k.cx, k.cy, k.k1, k.k2, k.k3, k.p1, k.p2, f.t_s}) {
    if (!std::isfinite(v)) throw DataError(path, "a non-finite principal point, distortion or t_s");
  }
  if (const std::string why = DescribePoseProblem(f.X_MC); !why.empty()) {
    throw DataError(path, "X_MC " + why);
  }
  if (!(std::abs(f.site_lat_rad) <= 0.5 * kPi) || !std::isfinite(f.site_lon_rad)) {
    throw DataError(path, "landing_frame: latitude beyond +-90 deg or a non-finite longitude");
  }
  return f;
}

void FixConfig::Validate() const {
  registration.Validate();
  if (!(prior_sigma_m > 0)) throw ConfigError("", 0, "prior_sigma_m", "must be > 0");
  if (!(prior_sigma_count > 0)) throw ConfigError("", 0, "prior_sigma_count", "must be > 0");
  if (!(min_pixel_sigma_px > 0)) throw ConfigError("", 0, "min_pixel_sigma_px", "must be > 0");
  if (!(map_sigma_px >= 0)) throw ConfigError("", 0, "map_sigma_px", "must be >= 0");
  if (!(min_scale > 0)) throw ConfigError("", 0, "min_scale", "must be > 0");
}

PositionFixer::PositionFixer(const MapDatabase& map, FixConfig config)
    : map_(map),
      config_((config.Validate(), config)),
      registrar_(map.CalcMapImage(), config.registration) {}

PositionFixer::~PositionFixer() = default;

void PositionFixer::set_prior_sigma_m(double sigma_m) {
  TRNSIM_DEMAND(sigma_m > 0 && std::isfinite(sigma_m));
  config_.prior_sigma_m = sigma_m;
}

namespace {

// Intersection of the ray c + t u (t > 0) with the map's DEM (NaN on a miss).
Eigen::Vector3d IntersectDem(const MapDatabase& map, const Eigen::Vector3d& c,
                             const Eigen::Vector3d& u) {
  const Ellipsoid& E = Ellipsoid::Moon();
  const Geodetic gc = E.CalcGeodetic(c);
  const Eigen::Vector3d up = E.CalcNormal(gc.lat_rad, gc.lon_rad);
  const double down = -u.dot(up);
  if (!(down > 0.05)) return Eigen::Vector3d::Constant(std::nan(""));
  // Start at the DEM height below the camera, then fixed-point on the height.
  const Eigen::Vector2d pc = map.CalcPixel(gc.lat_rad, gc.lon_rad);
  double h = map.CalcGeodetic(pc.x(), pc.y()).alt_m;
  if (!std::isfinite(h)) h = 0.0;
  double t = (gc.alt_m - h) / down;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p = c + t * u;
    const Geodetic g = E.CalcGeodetic(p);
    const Eigen::Vector2d px = map.CalcPixel(g.lat_rad, g.lon_rad);
    const double hd = map.CalcGeodetic(px.x(), px.y()).alt_m;
    if (!std::isfinite(hd)) return Eigen::Vector3d::Constant(std::nan(""));
    const double dt = (g.alt_m - hd) / down;
    t += dt;
    if (std::abs(dt) < 1e-3) break;
  }
  return c + t * u;
}

}  // namespace

Eigen::Matrix3d PositionFixer::CalcPriorHomography(const PinholeCamera& camera, const Pose& X_MC,
                                                   bool* ok) const {
  std::vector<cv::Point2f> from, to;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector2d px((camera.width - 1) * j / 4.0, (camera.height - 1) * i / 4.0);
      const Eigen::Vector3d u = X_MC.linear() * camera.CalcRay_C(px);
      const Eigen::Vector3d P = IntersectDem(map_, X_MC.translation(), u);
      if (!P.allFinite()) continue;
      const Eigen::Vector2d m = map_.CalcPixelOfPoint(P);
      from.emplace_back(float(px.x()), float(px.y()));
      to.emplace_back(float(m.x()), float(m.y()));
    }
  }
  *ok = false;
  if (from.size() < 4) return Eigen::Matrix3d::Identity();
  const cv::Mat H = cv::findHomography(from, to, 0);
  if (H.empty()) return Eigen::Matrix3d::Identity();
  Eigen::Matrix3d E;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) E(r, c) = H.at<double>(r, c);
  }
  *ok = E.allFinite();
  return E / E(2, 2);
}

PositionFix PositionFixer::CalcFix(const GrayImage& image_in, const PinholeCamera& camera_in,
                                   const Pose& X_MC_prior) {
  const auto t0 = std::chrono::steady_clock::now();
  PositionFix fix;
  auto done = [&]() {
    fix.runtime_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return fix;
  };
  bool ok = false;
  RegistrationPrior prior;
  prior.H_map_image = CalcPriorHomography(camera_in, X_MC_prior, &ok);
  if (!ok) {
    fix.reason = "the prior view does not see the map";
    return done();
  }
  // An image much finer than the map is reduced by an integer box filter
  // first (intrinsics scaled with it), so that the registration sees
  // >= min_scale map px per image px.
  PinholeCamera camera = camera_in;
  GrayImage reduced;
  const GrayImage* image = &image_in;
  {
    double w;
    const Eigen::Vector2d c(0.5 * (camera.width - 1), 0.5 * (camera.height - 1));
    const Eigen::Matrix3d& H = prior.H_map_image;
    const Eigen::Vector3d q = H * Eigen::Vector3d(c.x(), c.y(), 1.0);
    w = q.z();
    const Eigen::Vector2d m = q.head<2>() / w;
    const Eigen::Matrix2d J = (H.topLeftCorner<2, 2>() - m * H.block<1, 2>(2, 0)) / w;
    const double s = std::sqrt(std::abs(J.determinant()));
    const int k = s < config_.min_scale ? static_cast<int>(std::ceil(config_.min_scale / s)) : 1;
    fix.downsample = k;
    if (k > 1) {
      reduced.width = image_in.width / k;
      reduced.height = image_in.height / k;
      reduced.pixels.assign(static_cast<size_t>(reduced.width) * reduced.height, 0.0f);
      for (int r = 0; r < reduced.height; ++r) {
        for (int cc = 0; cc < reduced.width; ++cc) {
          double sum = 0;
          for (int dr = 0; dr < k; ++dr) {
            for (int dc = 0; dc < k; ++dc) {
              sum +=
                  image_in.pixels[static_cast<size_t>(r * k + dr) * image_in.width + cc * k + dc];
            }
          }
          reduced.pixels[static_cast<size_t>(r) * reduced.width + cc] =
              static_cast<float>(sum / (k * k));
        }
      }
      image = &reduced;
      camera.width = reduced.width;
      camera.height = reduced.height;
      camera.fx /= k;
      camera.fy /= k;
      camera.cx = (camera.cx + 0.5) / k - 0.5;
      camera.cy = (camera.cy + 0.5) / k - 0.5;
      prior.H_map_image = CalcPriorHomography(camera, X_MC_prior, &ok);
      if (!ok) {
        fix.reason = "the prior view does not see the map";
        return done();
      }
    }
  }
  prior.has_homography = true;
  prior.has_center = true;
  prior.center_in_map_px =
      ApplyHomography(prior.H_map_image, {0.5 * (camera.width - 1), 0.5 * (camera.height - 1)});
  prior.center_sigma_px = config_.prior_sigma_m / map_.config().gsd_m;
  fix.registration = registrar_.Register(*image, prior);
  if (!fix.registration.ok()) {
    fix.reason = "registration failed: " + fix.registration.reason;
    return done();
  }
  // Terrain points and rays.
  const Eigen::Matrix3d& R_MC = X_MC_prior.linear();
  std::vector<Eigen::Vector3d> P;
  std::vector<Eigen::Vector2d> n;
  for (const Correspondence& c : fix.registration.correspondences) {
    const Eigen::Vector3d p = map_.CalcPointM(c.map_px.x(), c.map_px.y());
    if (!p.allFinite()) continue;
    P.push_back(p);
    n.push_back(camera.CalcNormalized(c.image_px));
  }
  const int N = static_cast<int>(P.size());
  fix.points = N;
  if (N < 6) {
    fix.reason = fmt::format("only {} correspondences on the DEM", N);
    return done();
  }
  // Linear start: the point nearest to all rays.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector3d u = (R_MC * Eigen::Vector3d(n[i].x(), n[i].y(), 1.0)).normalized();
    const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() - u * u.transpose();
    A += Q;
    b += Q * P[i];
  }
  Eigen::Vector3d c = A.ldlt().solve(b);
  // Gauss-Newton on the normalized reprojection error.
  Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
  double ss = 0;
  for (int it = 0; it < 8; ++it) {
    JtJ.setZero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    ss = 0;
    for (int i = 0; i < N; ++i) {
      const Eigen::Vector3d q = R_MC.transpose() * (P[i] - c);
      if (!(q.z() > 0)) continue;
      const Eigen::Vector2d r = Eigen::Vector2d(q.x() / q.z(), q.y() / q.z()) - n[i];
      Eigen::Matrix<double, 2, 3> dpi;
      dpi << 1.0 / q.z(), 0, -q.x() / (q.z() * q.z()), 0, 1.0 / q.z(), -q.y() / (q.z() * q.z());
      const Eigen::Matrix<double, 2, 3> J = -dpi * R_MC.transpose();
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * r;
      ss += r.squaredNorm();
    }
    const Eigen::Vector3d dc = -JtJ.ldlt().solve(Jtr);
    c += dc;
    if (dc.norm() < 1e-4) break;
  }
  const double f = 0.5 * (camera.fx + camera.fy);
  const double s2 =
      std::max(ss / std::max(1, 2 * N - 3), std::pow(config_.min_pixel_sigma_px / f, 2));
  fix.residual_rms_px = std::sqrt(ss / N) * f;
  Eigen::Matrix3d cov = s2 * JtJ.inverse();
  const LandingFrame Lc = map_.CalcCenterFrame();
  const double sm = config_.map_sigma_px * map_.config().gsd_m;
  const Eigen::Vector3d floor_enu(sm * sm, sm * sm, 4 * sm * sm);
  cov += Lc.R_ML() * floor_enu.asDiagonal() * Lc.R_ML().transpose();
  fix.p_MC_M = c;
  fix.cov_p_M = 0.5 * (cov + cov.transpose());
  // Consistency with the prior (horizontal, in the local ENU at the prior).
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(X_MC_prior.translation());
  const Eigen::Vector3d d_enu =
      Ellipsoid::Moon().CalcRotationEnu(g.lat_rad, g.lon_rad).transpose() *
      (c - X_MC_prior.translation());
  const double lim = config_.prior_sigma_count * config_.prior_sigma_m + 2 * map_.config().gsd_m;
  const double off = d_enu.head<2>().norm();
  fix.prior_offset_sigma = off / config_.prior_sigma_m;
  if (!c.allFinite()) {
    fix.reason = "the position solve diverged";
    return done();
  }
  fix.outside_prior = off > lim || fix.registration.outside_prior;
  if (off > lim && config_.registration.reject_outside_prior) {
    fix.reason = fmt::format("position {:.0f} m from the prior (limit {:.0f} m)", off, lim);
    return done();
  }
  if (fix.outside_prior) {
    fix.reason = fmt::format("outside the prior: position {:.0f} m from it ({:.1f} sigma)", off,
                             fix.prior_offset_sigma);
  }
  fix.valid = true;
  return done();
}

std::string PositionFix::ToJson(const LandingFrame& L, const Eigen::Vector3d& prior_p_MC_M) const {
  using nlohmann::json;
  auto vec = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  auto mat = [](const Eigen::Matrix3d& m) {
    json rows = json::array();
    for (int r = 0; r < 3; ++r) rows.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
    return rows;
  };
  json j;
  j["status"] = valid ? "ok" : "failed";
  j["reason"] = reason;
  j["method"] = RegistrationMethodToString(registration.method);
  j["inliers"] = registration.inliers;
  j["points"] = points;
  j["downsample"] = downsample;
  j["score"] = registration.score;
  j["residual_rms_px"] = residual_rms_px;
  j["runtime_ms"] = runtime_ms;
  j["landing_frame"] = {{"lat_deg", L.lat_rad() * kRadToDeg}, {"lon_deg", L.lon_rad() * kRadToDeg}};
  j["prior"] = {{"p_MC_M", vec(prior_p_MC_M)}, {"p_LC_L", vec(L.ToL(prior_p_MC_M))}};
  if (valid) {
    const Eigen::Matrix3d cov_L = L.R_ML().transpose() * cov_p_M * L.R_ML();
    j["p_MC_M"] = vec(p_MC_M);
    j["cov_p_M"] = mat(cov_p_M);
    j["p_LC_L"] = vec(L.ToL(p_MC_M));
    j["cov_p_L"] = mat(cov_L);
    j["sigma_enu_m"] = vec(cov_L.diagonal().cwiseSqrt());
  } else {
    j["p_MC_M"] = nullptr;
    j["cov_p_M"] = nullptr;
    j["p_LC_L"] = nullptr;
    j["cov_p_L"] = nullptr;
    j["sigma_enu_m"] = nullptr;
  }
  j["registration"] = nlohmann::json::parse(registration.ToJson());
  return j.dump(2) + "\n";
}

}  // namespace trnsim::trn

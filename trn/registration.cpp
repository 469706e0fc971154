// Image-to-map registration (see trn/registration.h). OpenCV stays in this file.

#include "trn/registration.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "core/errors.h"
#include "core/memory.h"
#include "core/output.h"
#include "render/image_io.h"

namespace trnsim::trn {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// ---------------------------------------------------------------- images ---

cv::Mat ToMat(const GrayImage& image) {
  TRNSIM_DEMAND(image.pixels.size() == static_cast<size_t>(image.width) * image.height);
  cv::Mat m(image.height, image.width, CV_32F);
  std::copy(image.pixels.begin(), image.pixels.end(), m.ptr<float>(0));
  return m;
}

struct Levels {
  double p01 = 0, p50 = 0, p99 = 0;
};

// Percentiles of the finite pixels (a regular subsample of at most ~65k).
Levels CalcLevels(const cv::Mat& f) {
  std::vector<float> v;
  const size_t n = f.total();
  const size_t step = std::max<size_t>(1, n / 65536);
  v.reserve(n / step + 1);
  const float* p = f.ptr<float>(0);
  for (size_t i = 0; i < n; i += step) {
    if (std::isfinite(p[i])) v.push_back(p[i]);
  }
  Levels l;
  if (v.empty()) return l;
  auto pct = [&](double q) {
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return static_cast<double>(v[k]);
  };
  l.p01 = pct(0.01);
  l.p50 = pct(0.5);
  l.p99 = pct(0.99);
  return l;
}

// Robust contrast: (p99 - p1) / (|p50| + (p99 - p1) + tiny); 0 for a blank image.
double CalcContrast(const Levels& l) {
  const double spread = l.p99 - l.p01;
  if (!(spread > 0)) return 0.0;
  return spread / (std::abs(l.p50) + spread);
}

// A normalized image: [0, 1] float (percentile stretch, NaN -> 0) and its 8-bit copy.
struct Normalized {
  cv::Mat f;   // CV_32F
  cv::Mat u8;  // CV_8U
  double contrast = 0;
};

Normalized Normalize(const cv::Mat& raw) {
  Normalized n;
  const Levels l = CalcLevels(raw);
  n.contrast = CalcContrast(l);
  const double spread = std::max(l.p99 - l.p01, 1e-12);
  n.f.create(raw.size(), CV_32F);
  for (int r = 0; r < raw.rows; ++r) {
    const float* s = raw.ptr<float>(r);
    float* d = n.f.ptr<float>(r);
    for (int c = 0; c < raw.cols; ++c) {
      const double x = std::isfinite(s[c]) ? (s[c] - l.p01) / spread : 0.0;
      d[c] = static_cast<float>(std::clamp(x, -0.05, 1.05));
    }
  }
  n.f.convertTo(n.u8, CV_8U, 255.0 / 1.1, 0.05 * 255.0 / 1.1);
  return n;
}

// ------------------------------------------------------------ homographies ---

cv::Mat ToCv(const Eigen::Matrix3d& H) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = H(r, c);
  }
  return m;
}

Eigen::Matrix3d FromCv(const cv::Mat& m) {
  Eigen::Matrix3d H;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) H(r, c) = m.at<double>(r, c);
  }
  return H / H(2, 2);
}

Eigen::Matrix3d Translation(double x, double y) {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = x;
  T(1, 2) = y;
  return T;
}

// Similarity about the origin: map = s R(theta) image.
Eigen::Matrix3d Similarity(double theta, double s) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(0, 0) = s * std::cos(theta);
  S(0, 1) = -s * std::sin(theta);
  S(1, 0) = s * std::sin(theta);
  S(1, 1) = s * std::cos(theta);
  return S;
}

// Jacobian of the map point with respect to the image point at p; *w the projective depth.
Eigen::Matrix2d CalcJacobian(const Eigen::Matrix3d& H, const Eigen::Vector2d& p, double* w) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1.0);
  *w = q.z();
  const Eigen::Vector2d m = q.head<2>() / q.z();
  Eigen::Matrix2d J = H.topLeftCorner<2, 2>() - m * H.block<1, 2>(2, 0);
  return J / q.z();
}

double RotationOf(const Eigen::Matrix2d& J) {
  return std::atan2(J(1, 0) - J(0, 1), J(0, 0) + J(1, 1));
}

double WrapAngle(double a) {
  while (a > 3.14159265358979323846) a -= 2 * 3.14159265358979323846;
  while (a < -3.14159265358979323846) a += 2 * 3.14159265358979323846;
  return a;
}

Eigen::Vector2d Center(const cv::Size& s) { return {0.5 * (s.width - 1), 0.5 * (s.height - 1)}; }

// Fits H to the correspondences: RANSAC at `threshold`, then least squares on
// its inliers. Returns false when fewer than `min_points` are left.
bool FitHomography(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                   double threshold, int max_iters, int min_points, Eigen::Matrix3d* H,
                   std::vector<uchar>* inlier_mask) {
  if (static_cast<int>(from.size()) < std::max(min_points, 4)) return false;
  std::vector<uchar> mask;
  cv::Mat Hr = cv::findHomography(from, to, cv::RANSAC, threshold, mask, max_iters, 0.999);
  if (Hr.empty()) return false;
  std::vector<cv::Point2f> f, t;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) {
      f.push_back(from[i]);
      t.push_back(to[i]);
    }
  }
  if (static_cast<int>(f.size()) < std::max(min_points, 4)) return false;
  cv::Mat Hl = cv::findHomography(f, t, 0);
  if (Hl.empty()) Hl = Hr;
  *H = FromCv(Hl);
  if (!H->allFinite()) return false;
  // Inliers of the final fit.
  inlier_mask->assign(from.size(), 0);
  for (size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector2d m = ApplyHomography(*H, {from[i].x, from[i].y});
    (*inlier_mask)[i] = (m - Eigen::Vector2d(to[i].x, to[i].y)).norm() <= threshold ? 1 : 0;
  }
  return true;
}

// The map warped into the image frame by H (dst(x) = map(H x)) and its validity mask.
void WarpMapToImage(const cv::Mat& map_f, const Eigen::Matrix3d& H, const cv::Size& size,
                    cv::Mat* warped, cv::Mat* valid) {
  const cv::Mat Hc = ToCv(H);
  cv::warpPerspective(map_f, *warped, Hc, size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  const cv::Mat ones(map_f.size(), CV_8U, cv::Scalar(255));
  cv::warpPerspective(ones, *valid, Hc, size, cv::INTER_NEAREST | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
}

double SubPixel(float a, float b, float c) {
  const double d = a - 2.0 * b + c;
  if (!(d < 0)) return 0.0;
  return std::clamp(0.5 * (a - c) / d, -0.5, 0.5);
}

// Two nearest neighbours by Hamming distance (binary descriptors, rows of
// bytes) and Lowe's ratio test; calls add(query, train) for each accepted
// match. A plain loop over 64-bit words with hardware popcount: OpenCV's
// BFMatcher pays a traced call per descriptor pair.
template <int kWords, typename Add>
__attribute__((target("popcnt"))) void MatchHammingWords(const std::vector<uint64_t>& q, int nq,
                                                         const std::vector<uint64_t>& t, int nt,
                                                         double ratio, const Add& add) {
  for (int i = 0; i < nq; ++i) {
    const uint64_t* a = &q[static_cast<size_t>(i) * kWords];
    int best = 1 << 30, second = 1 << 30, best_j = -1;
    for (int j = 0; j < nt; ++j) {
      const uint64_t* b = &t[static_cast<size_t>(j) * kWords];
      int d = 0;
      for (int k = 0; k < kWords; ++k) d += std::popcount(a[k] ^ b[k]);
      if (d < second) {
        if (d < best) {
          second = best;
          best = d;
          best_j = j;
        } else {
          second = d;
        }
      }
    }
    if (best_j >= 0 && best < ratio * second) add(i, best_j);
  }
}

template <typename Add>
void MatchHamming(const cv::Mat& query, const cv::Mat& train, double ratio, const Add& add) {
  const int bytes = query.cols;
  const int words = bytes <= 32 ? 4 : 8;
  TRNSIM_DEMAND(bytes <= 64 && train.cols == bytes);
  auto pack = [&](const cv::Mat& d) {
    std::vector<uint64_t> w(static_cast<size_t>(d.rows) * words, 0);
    for (int r = 0; r < d.rows; ++r) {
      std::memcpy(&w[static_cast<size_t>(r) * words], d.ptr<uchar>(r), bytes);
    }
    return w;
  };
  const std::vector<uint64_t> q = pack(query), t = pack(train);
  if (words == 4) {
    MatchHammingWords<4>(q, query.rows, t, train.rows, ratio, add);
  } else {
    MatchHammingWords<8>(q, query.rows, t, train.rows, ratio, add);
  }
}

}  // namespace

// ------------------------------------------------------------ enum strings ---

std::string RegistrationMethodToString(RegistrationMethod method) {
  switch (method) {
    case RegistrationMethod::kOrb:
      return "orb";
    case RegistrationMethod::kAkaze:
      return "akaze";
    case RegistrationMethod::kSift:
      return "sift";
    case RegistrationMethod::kNcc:
      return "ncc";
    case RegistrationMethod::kAuto:
      return "auto";
  }
  return "auto";
}

RegistrationMethod StringToRegistrationMethod(std::string_view name) {
  for (RegistrationMethod m :
       {RegistrationMethod::kOrb, RegistrationMethod::kAkaze, RegistrationMethod::kSift,
        RegistrationMethod::kNcc, RegistrationMethod::kAuto}) {
    if (name == RegistrationMethodToString(m)) return m;
  }
  throw ConfigError(
      "", 0, "method",
      fmt::format("unknown registration method '{}' (orb, akaze, sift, ncc, auto)", name));
}

std::string RegistrationStatusToString(RegistrationStatus status) {
  return status == RegistrationStatus::kOk ? "ok" : "failed";
}

void RegistrationConfig::Validate() const {
  auto fail = [](const char* key, const std::string& msg) { throw ConfigError("", 0, key, msg); };
  if (threads < 0) fail("threads", "must be >= 0");
  if (max_image_features < 50) fail("max_image_features", "must be >= 50");
  if (max_map_features < 50) fail("max_map_features", "must be >= 50");
  if (orb_max_image_features < 50) fail("orb_max_image_features", "must be >= 50");
  if (orb_max_map_features < 50) fail("orb_max_map_features", "must be >= 50");
  if (!(ratio_test > 0 && ratio_test < 1)) fail("ratio_test", "must be in (0, 1)");
  if (!(ransac_threshold_px > 0)) fail("ransac_threshold_px", "must be > 0");
  if (ransac_max_iterations < 10) fail("ransac_max_iterations", "must be >= 10");
  if (coarse_max_size_px < 64) fail("coarse_max_size_px", "must be >= 64");
  if (!(coarse_rotation_range_deg >= 0 && coarse_rotation_range_deg <= 180))
    fail("coarse_rotation_range_deg", "must be in [0, 180]");
  if (!(coarse_rotation_step_deg > 0)) fail("coarse_rotation_step_deg", "must be > 0");
  if (!(coarse_scale_min > 0 && coarse_scale_max >= coarse_scale_min))
    fail("coarse_scale_min", "need 0 < coarse_scale_min <= coarse_scale_max");
  if (!(coarse_scale_step > 1)) fail("coarse_scale_step", "must be > 1");
  if (fine_grid < 3) fail("fine_grid", "must be >= 3");
  if (fine_template_px < 9 || fine_template_px % 2 == 0) fail("fine_template_px", "odd, >= 9");
  if (fine_search_px < 2) fail("fine_search_px", "must be >= 2");
  if (!(fine_min_ncc > 0 && fine_min_ncc < 1)) fail("fine_min_ncc", "must be in (0, 1)");
  if (!(fine_ransac_threshold_px > 0)) fail("fine_ransac_threshold_px", "must be > 0");
  if (min_inliers < 5) fail("min_inliers", "must be >= 5 (4 points always fit a homography)");
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction < 1))
    fail("min_inlier_fraction", "must be in [0, 1)");
  if (!(min_scale > 0 && max_scale > min_scale)) fail("min_scale", "need 0 < min < max_scale");
  if (!(max_anisotropy >= 1)) fail("max_anisotropy", "must be >= 1");
  if (!(max_scale_variation >= 1)) fail("max_scale_variation", "must be >= 1");
  if (!(min_overlap > 0 && min_overlap <= 1)) fail("min_overlap", "must be in (0, 1]");
  if (!(min_dense_ncc > -1 && min_dense_ncc < 1)) fail("min_dense_ncc", "must be in (-1, 1)");
  if (!(prior_scale_tolerance > 0)) fail("prior_scale_tolerance", "must be > 0");
  if (!(prior_rotation_tolerance_deg > 0)) fail("prior_rotation_tolerance_deg", "must be > 0");
  if (!(prior_sigma_count > 0)) fail("prior_sigma_count", "must be > 0");
}

Eigen::Vector2d ApplyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1.0);
  return q.head<2>() / q.z();
}

std::string RegistrationResult::BriefReport() const {
  if (!ok()) {
    return fmt::format("failed {}: {} ({:.0f} ms)", RegistrationMethodToString(method), reason,
                       runtime_ms);
  }
  return fmt::format("ok {}: {} inliers, score {:.2f}, centre ({:.1f}, {:.1f}) px, {:.0f} ms",
                     RegistrationMethodToString(method), inliers, score, image_center_in_map_px.x(),
                     image_center_in_map_px.y(), runtime_ms);
}

std::string RegistrationResult::ToJson() const {
  using nlohmann::json;
  json j;
  j["status"] = RegistrationStatusToString(status);
  j["reason"] = reason;
  j["method"] = RegistrationMethodToString(method);
  json h = json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) h.push_back(ok() ? H_map_image(r, c) : 0.0);
  }
  j["homography"] = h;
  j["inliers"] = inliers;
  j["matches"] = matches;
  j["score"] = score;
  j["image_center_in_map_px"] =
      ok() ? json::array({image_center_in_map_px.x(), image_center_in_map_px.y()})
           : json::array({nullptr, nullptr});
  j["residual_rms_px"] = residual_rms_px;
  j["runtime_ms"] = runtime_ms;
  return j.dump(2) + "\n";
}

GrayImage LoadGrayImage(const std::filesystem::path& path) {
  if (!PathExists(path)) throw DataError(path, "no such image");
  // Only PNG, TIFF and binary PGM/PPM reach a decoder: OpenCV picks one of
  // its dozen (DICOM, JPEG 2000, OpenEXR, ...) from the first bytes.
  if (SniffImageFormat(path) == ImageFormat::kUnknown) {
    throw DataError(path, "not a PNG, TIFF or binary PGM (P5) image");
  }
  // OpenCV decodes headers of up to 2^30 pixels before anything can be
  // checked; GDAL reads the size from the header alone.
  const auto [w, h] = ProbeImageSize(path);
  if (w <= 0 || h <= 0)
    throw DataError(path, "unreadable image header (a truncated or corrupt file?)");
  const std::string too_big =
      CheckMemoryBudget(12.0 * w * h, fmt::format("{} x {} pixels, decoded and as float32", w, h));
  if (!too_big.empty()) throw DataError(path, "the image " + too_big);
  cv::Mat m;
  try {
    // imread throws for some headers (a height over 2^20 rows) instead of
    // returning an empty image.
    m = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw DataError(path, fmt::format("unreadable image ({})", e.err));
  }
  if (m.empty()) throw DataError(path, "not a readable image (PNG, TIFF, PGM)");
  if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
  if (m.channels() != 1) throw DataError(path, "not a grayscale image");
  cv::Mat f;
  m.convertTo(f, CV_32F);
  if (f.cols < 16 || f.rows < 16) throw DataError(path, "image smaller than 16 x 16 pixels");
  GrayImage g;
  g.width = f.cols;
  g.height = f.rows;
  g.pixels.resize(f.total());
  for (int r = 0; r < f.rows; ++r) {
    std::copy(f.ptr<float>(r), f.ptr<float>(r) + f.cols, g.pixels.begin() + size_t(r) * f.cols);
  }
  return g;
}

// ================================================================ registrar ===

struct ImageRegistrar::Impl {
  const RegistrationConfig& cfg;
  Normalized map;
  struct Features {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
  };
  std::map<RegistrationMethod, Features> map_features;
  std::map<int, cv::Mat> map_pyramid;  // key: reduction factor * 1000

  Impl(const RegistrationConfig& c, const GrayImage& m) : cfg(c), map(Normalize(ToMat(m))) {}

  // ------------------------------------------------------------ features ---
  static cv::Ptr<cv::Feature2D> MakeDetector(RegistrationMethod m, int max_features) {
    switch (m) {
      case RegistrationMethod::kOrb:
        return cv::ORB::create(max_features, 1.2f, 8, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31, 12);
      case RegistrationMethod::kAkaze:
        return cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, 0.0008f, 4, 4);
      case RegistrationMethod::kSift:
        return cv::SIFT::create(max_features);
      default:
        TRNSIM_DEMAND(false);
    }
    return {};
  }

  static Features Detect(RegistrationMethod m, const cv::Mat& u8, int max_features) {
    Features f;
    cv::Ptr<cv::Feature2D> det = MakeDetector(m, max_features);
    if (m == RegistrationMethod::kAkaze) {
      det->detect(u8, f.keypoints);
      cv::KeyPointsFilter::retainBest(f.keypoints, max_features);
      det->compute(u8, f.keypoints, f.descriptors);
    } else {
      det->detectAndCompute(u8, cv::noArray(), f.keypoints, f.descriptors);
    }
    return f;
  }

  const Features& MapFeatures(RegistrationMethod m) {
    auto it = map_features.find(m);
    if (it == map_features.end()) {
      const int n = m == RegistrationMethod::kOrb ? cfg.orb_max_map_features : cfg.max_map_features;
      it = map_features.emplace(m, Detect(m, map.u8, n)).first;
    }
    return it->second;
  }

  // Feature matching and RANSAC; on success *H is the coarse homography.
  std::string MatchFeatures(RegistrationMethod m, const Normalized& img,
                            const RegistrationPrior& prior, Eigen::Matrix3d* H, int* matches,
                            int* inliers) {
    const Features& mf = MapFeatures(m);
    const Features fi =
        Detect(m, img.u8,
               m == RegistrationMethod::kOrb ? cfg.orb_max_image_features : cfg.max_image_features);
    if (fi.keypoints.size() < static_cast<size_t>(cfg.min_inliers)) {
      return fmt::format("too few features in the image ({})", fi.keypoints.size());
    }
    // Map features inside the prior's window.
    std::vector<int> idx;
    if (prior.has_center) {
      const double smax =
          prior.has_homography
              ? 1.5 * std::sqrt(std::abs(prior.H_map_image.topLeftCorner<2, 2>().determinant()))
              : cfg.max_scale;
      const double radius = cfg.prior_sigma_count * prior.center_sigma_px + 2.0 +
                            0.5 * smax * std::hypot(img.f.cols, img.f.rows);
      for (int i = 0; i < static_cast<int>(mf.keypoints.size()); ++i) {
        const cv::Point2f& p = mf.keypoints[i].pt;
        if (std::hypot(p.x - prior.center_in_map_px.x(), p.y - prior.center_in_map_px.y()) <=
            radius)
          idx.push_back(i);
      }
    } else {
      idx.resize(mf.keypoints.size());
      for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
    }
    if (idx.size() < static_cast<size_t>(cfg.min_inliers)) {
      return fmt::format("too few map features in the search window ({})", idx.size());
    }
    cv::Mat md(static_cast<int>(idx.size()), mf.descriptors.cols, mf.descriptors.type());
    for (size_t k = 0; k < idx.size(); ++k) mf.descriptors.row(idx[k]).copyTo(md.row(int(k)));
    std::vector<cv::Point2f> from, to;
    auto add = [&](int q, int t) {
      from.push_back(fi.keypoints[q].pt);
      to.push_back(mf.keypoints[idx[t]].pt);
    };
    if (m == RegistrationMethod::kSift) {
      cv::BFMatcher matcher(cv::NORM_L2);
      std::vector<std::vector<cv::DMatch>> knn;
      matcher.knnMatch(fi.descriptors, md, knn, 2);
      for (const auto& k : knn) {
        if (k.size() == 2 && k[0].distance < cfg.ratio_test * k[1].distance) {
          add(k[0].queryIdx, k[0].trainIdx);
        }
      }
    } else {
      MatchHamming(fi.descriptors, md, cfg.ratio_test, add);
    }
    *matches = static_cast<int>(from.size());
    if (*matches < cfg.min_inliers) {
      return fmt::format("too few matches after the ratio test ({})", *matches);
    }
    std::vector<uchar> mask;
    if (!FitHomography(from, to, cfg.ransac_threshold_px, cfg.ransac_max_iterations,
                       cfg.min_inliers, H, &mask)) {
      return fmt::format("no RANSAC homography with >= {} inliers among {} matches",
                         cfg.min_inliers, *matches);
    }
    *inliers = static_cast<int>(std::count(mask.begin(), mask.end(), 1));
    if (*inliers < cfg.min_inliers) {
      return fmt::format("too few RANSAC inliers ({} of {} matches)", *inliers, *matches);
    }
    if (*inliers < cfg.min_inlier_fraction * *matches) {
      return fmt::format("inlier fraction too small ({} of {} matches)", *inliers, *matches);
    }
    return "";
  }

  // --------------------------------------------------------- correlation ---
  const cv::Mat& MapAt(double f) {
    const int key = static_cast<int>(std::lround(f * 1000));
    auto it = map_pyramid.find(key);
    if (it == map_pyramid.end()) {
      cv::Mat r;
      if (f <= 1.0) {
        r = map.f;
      } else {
        cv::resize(map.f, r,
                   cv::Size(std::max(8, int(std::lround(map.f.cols / f))),
                            std::max(8, int(std::lround(map.f.rows / f)))),
                   0, 0, cv::INTER_AREA);
      }
      it = map_pyramid.emplace(key, r).first;
    }
    return it->second;
  }

  struct Hypothesis {
    double theta = 0, scale = 1, ncc = -2;
    double significance = -1e300;  ///< ncc * template edge: ~ ncc * sqrt(samples)
    Eigen::Vector2d center_map_px = Eigen::Vector2d::Zero();
  };

  // Best similarity (rotation, scale, translation) of the image in the map on
  // the level reduced by f; `roi_radius` > 0 restricts the image centre to
  // within that distance [full map px] of `roi_center`.
  Hypothesis SearchSimilarity(const cv::Mat& img_f, double f, const std::vector<double>& thetas,
                              const std::vector<double>& scales, const Eigen::Vector2d& roi_center,
                              double roi_radius) {
    const cv::Mat& mapA = MapAt(f);
    const double fx = double(map.f.cols) / mapA.cols, fy = double(map.f.rows) / mapA.rows;
    cv::Mat imgA;
    if (f > 1.0) {
      cv::resize(img_f, imgA,
                 cv::Size(std::max(8, int(std::lround(img_f.cols / f))),
                          std::max(8, int(std::lround(img_f.rows / f)))),
                 0, 0, cv::INTER_AREA);
    } else {
      imgA = img_f;
    }
    const double fix = double(img_f.cols) / imgA.cols;
    // ROI on the coarse map (in coarse pixels, of template centres).
    Hypothesis best;
    for (double s : scales) {
      for (double th : thetas) {
        const double c = std::abs(std::cos(th)), sn = std::abs(std::sin(th));
        // Scale between the coarse image and the coarse map.
        const double sc = s * (fix / fx);
        int a = static_cast<int>(std::floor(sc * std::min(imgA.cols, imgA.rows) / (c + sn)));
        a = std::min(a, std::min(mapA.cols, mapA.rows) - 4);
        if (a < 32) continue;  // small templates give spurious peaks
        // Template: the image rotated and scaled about its centre into an a x a canvas.
        const Eigen::Vector2d ci = Center(imgA.size());
        const double tc = 0.5 * (a - 1);
        cv::Mat M = (cv::Mat_<double>(2, 3) << sc * std::cos(th), -sc * std::sin(th), 0,
                     sc * std::sin(th), sc * std::cos(th), 0);
        M.at<double>(0, 2) = tc - (M.at<double>(0, 0) * ci.x() + M.at<double>(0, 1) * ci.y());
        M.at<double>(1, 2) = tc - (M.at<double>(1, 0) * ci.x() + M.at<double>(1, 1) * ci.y());
        cv::Mat T;
        cv::warpAffine(imgA, T, M, cv::Size(a, a), cv::INTER_LINEAR, cv::BORDER_REFLECT);
        cv::Scalar mean, sd;
        cv::meanStdDev(T, mean, sd);
        if (sd[0] < 1e-4) continue;
        // The search region of the coarse map.
        cv::Rect region(0, 0, mapA.cols, mapA.rows);
        if (roi_radius > 0) {
          const double cx = (roi_center.x() + 0.5) / fx - 0.5,
                       cy = (roi_center.y() + 0.5) / fy - 0.5;
          const double r = roi_radius / std::min(fx, fy) + 1;
          const int x0 = std::max(0, int(std::floor(cx - r - tc))),
                    y0 = std::max(0, int(std::floor(cy - r - tc)));
          const int x1 = std::min(mapA.cols, int(std::ceil(cx + r + tc + 1))),
                    y1 = std::min(mapA.rows, int(std::ceil(cy + r + tc + 1)));
          region = cv::Rect(x0, y0, x1 - x0, y1 - y0);
        }
        if (region.width < a || region.height < a) continue;
        cv::Mat R;
        cv::matchTemplate(mapA(region), T, R, cv::TM_CCOEFF_NORMED);
        double vmax;
        cv::Point loc;
        cv::minMaxLoc(R, nullptr, &vmax, nullptr, &loc);
        // Ranked by significance: a small template reaches a high NCC by chance.
        if (!std::isfinite(vmax) || vmax * a <= best.significance) continue;
        double dx = 0, dy = 0;
        if (loc.x > 0 && loc.x < R.cols - 1)
          dx = SubPixel(R.at<float>(loc.y, loc.x - 1), R.at<float>(loc.y, loc.x),
                        R.at<float>(loc.y, loc.x + 1));
        if (loc.y > 0 && loc.y < R.rows - 1)
          dy = SubPixel(R.at<float>(loc.y - 1, loc.x), R.at<float>(loc.y, loc.x),
                        R.at<float>(loc.y + 1, loc.x));
        const double mx = region.x + loc.x + dx + tc, my = region.y + loc.y + dy + tc;
        best.ncc = vmax;
        best.significance = vmax * a;
        best.theta = th;
        best.scale = s;
        best.center_map_px = {(mx + 0.5) * fx - 0.5, (my + 0.5) * fy - 0.5};
      }
    }
    return best;
  }

  // Coarse homography by correlation: from the prior homography (a
  // translation search about it), else by a similarity search.
  std::string CoarseCorrelation(const Normalized& img, const RegistrationPrior& prior,
                                Eigen::Matrix3d* H, int* first_search_px) {
    const Eigen::Vector2d ci = Center(img.f.size());
    if (prior.has_homography) {
      // Search radius in image pixels.
      double w;
      const Eigen::Matrix2d J = CalcJacobian(prior.H_map_image, ci, &w);
      const double s = std::sqrt(std::abs(J.determinant()));
      const double sigma_px = prior.has_center ? prior.center_sigma_px : 0.0;
      const double r_img = (cfg.prior_sigma_count * sigma_px + 2.0) / std::max(s, 1e-6);
      const double f = std::max(1.0, r_img / 24.0);
      // Map warped into an expanded image canvas.
      const int pad = static_cast<int>(std::ceil(r_img)) + 2;
      const cv::Size canvas(img.f.cols + 2 * pad, img.f.rows + 2 * pad);
      cv::Mat warped, valid;
      WarpMapToImage(map.f, prior.H_map_image * Translation(-pad, -pad), canvas, &warped, &valid);
      const cv::Size small(std::max(8, int(std::lround(canvas.width / f))),
                           std::max(8, int(std::lround(canvas.height / f))));
      cv::Mat wA, iA;
      cv::resize(warped, wA, small, 0, 0, cv::INTER_AREA);
      cv::resize(img.f, iA,
                 cv::Size(std::max(8, int(std::lround(img.f.cols / f))),
                          std::max(8, int(std::lround(img.f.rows / f)))),
                 0, 0, cv::INTER_AREA);
      // The central 70 % of the image as the template.
      const int tw = std::max(8, int(0.7 * iA.cols)), th = std::max(8, int(0.7 * iA.rows));
      const cv::Rect tr((iA.cols - tw) / 2, (iA.rows - th) / 2, tw, th);
      cv::Mat R;
      cv::matchTemplate(wA, iA(tr), R, cv::TM_CCOEFF_NORMED);
      double vmax;
      cv::Point loc;
      cv::minMaxLoc(R, nullptr, &vmax, nullptr, &loc);
      if (!std::isfinite(vmax) || vmax < 0.2) {
        return fmt::format("no correlation peak about the prior (best NCC {:.2f})", vmax);
      }
      // Template top-left in the reduced canvas -> offset of the image in the canvas.
      const double fx = double(canvas.width) / wA.cols, fy = double(canvas.height) / wA.rows;
      const double fix = double(img.f.cols) / iA.cols, fiy = double(img.f.rows) / iA.rows;
      const double tx_full = (loc.x + 0.5) * fx - 0.5 - ((tr.x + 0.5) * fix - 0.5);
      const double ty_full = (loc.y + 0.5) * fy - 0.5 - ((tr.y + 0.5) * fiy - 0.5);
      const double dx = tx_full - pad, dy = ty_full - pad;
      *H = prior.H_map_image * Translation(dx, dy);
      *first_search_px = std::max(cfg.fine_search_px, int(std::ceil(1.5 * f)) + 2);
      return "";
    }
    // Similarity search: level A over the whole (or the prior's) range, then level B about it.
    const double fA =
        std::max(1.0, double(std::max(map.f.cols, map.f.rows)) / cfg.coarse_max_size_px);
    std::vector<double> thetas, scales;
    const double step = cfg.coarse_rotation_step_deg * kDeg;
    const int nt = static_cast<int>(std::floor(cfg.coarse_rotation_range_deg * kDeg / step + 1e-9));
    for (int k = -nt; k <= nt; ++k) thetas.push_back(k * step);
    for (double s = cfg.coarse_scale_min; s <= cfg.coarse_scale_max * 1.0001;
         s *= cfg.coarse_scale_step)
      scales.push_back(s);
    const Eigen::Vector2d rc = prior.has_center ? prior.center_in_map_px : Eigen::Vector2d::Zero();
    const double rr = prior.has_center ? cfg.prior_sigma_count * prior.center_sigma_px + 2.0 : 0.0;
    const Hypothesis a = SearchSimilarity(img.f, fA, thetas, scales, rc, rr);
    if (a.ncc < 0.2) {
      return fmt::format("no coarse correlation peak (best NCC {:.2f})", a.ncc);
    }
    const double fB = std::max(1.0, fA / 2.0);
    std::vector<double> tb, sb;
    for (int k = -3; k <= 3; ++k) {
      tb.push_back(a.theta + k * step / 6.0);
      sb.push_back(a.scale * std::pow(cfg.coarse_scale_step, k / 6.0));
    }
    Hypothesis b = SearchSimilarity(img.f, fB, tb, sb, a.center_map_px, 2.5 * fA + 2);
    // Level B's peaks are lower (finer detail); it falls back to level A (and a
    // wider first search) only when it finds nothing.
    const bool fallback = b.ncc < 0.15;
    if (fallback) b = a;
    *H = Translation(b.center_map_px.x(), b.center_map_px.y()) * Similarity(b.theta, b.scale) *
         Translation(-ci.x(), -ci.y());
    // Residual error at the image corners: rotation and scale steps of level B.
    const double radius = 0.5 * std::hypot(img.f.cols, img.f.rows);
    const double e =
        fallback
            ? radius * (step / 2.0 + (std::sqrt(cfg.coarse_scale_step) - 1)) + 2.0 * fA
            : radius * (step / 12.0 + (std::pow(cfg.coarse_scale_step, 1.0 / 12.0) - 1)) + 2.0 * fB;
    *first_search_px = std::max(cfg.fine_search_px, int(std::ceil(e)) + 2);
    return "";
  }

  // ---------------------------------------------------------- fine stage ---
  // One pass of template correlation about H; refits H. Returns "" on success.
  std::string FinePass(const Normalized& img, int search, Eigen::Matrix3d* H, int* matches,
                       std::vector<Correspondence>* inliers, double* rms) {
    cv::Mat warped, valid;
    WarpMapToImage(map.f, *H, img.f.size(), &warped, &valid);
    const int t = cfg.fine_template_px, half = t / 2;
    const int margin = half + search + 1;
    const int w = img.f.cols, h = img.f.rows;
    if (w <= 2 * margin + 1 || h <= 2 * margin + 1) {
      return fmt::format("image too small ({} x {}) for {} px templates and a {} px search", w, h,
                         t, search);
    }
    const int g = cfg.fine_grid;
    std::vector<cv::Point2f> from, to;
    for (int gy = 0; gy < g; ++gy) {
      for (int gx = 0; gx < g; ++gx) {
        const int cx =
            margin + static_cast<int>(std::lround((w - 1 - 2.0 * margin) * gx / (g - 1)));
        const int cy =
            margin + static_cast<int>(std::lround((h - 1 - 2.0 * margin) * gy / (g - 1)));
        const cv::Rect tr(cx - half, cy - half, t, t);
        const cv::Rect sr(cx - half - search, cy - half - search, t + 2 * search, t + 2 * search);
        // Every search pixel must lie on the map.
        if (cv::countNonZero(valid(sr)) < sr.area()) continue;
        cv::Scalar m1, s1, m2, s2;
        cv::meanStdDev(img.f(tr), m1, s1);
        cv::meanStdDev(warped(sr), m2, s2);
        if (s1[0] < 0.01 || s2[0] < 0.01) continue;  // no texture here
        cv::Mat R;
        cv::matchTemplate(warped(sr), img.f(tr), R, cv::TM_CCOEFF_NORMED);
        double vmax;
        cv::Point loc;
        cv::minMaxLoc(R, nullptr, &vmax, nullptr, &loc);
        if (!(vmax >= cfg.fine_min_ncc)) continue;
        if (loc.x == 0 || loc.y == 0 || loc.x == R.cols - 1 || loc.y == R.rows - 1) continue;
        const double dx = SubPixel(R.at<float>(loc.y, loc.x - 1), R.at<float>(loc.y, loc.x),
                                   R.at<float>(loc.y, loc.x + 1));
        const double dy = SubPixel(R.at<float>(loc.y - 1, loc.x), R.at<float>(loc.y, loc.x),
                                   R.at<float>(loc.y + 1, loc.x));
        const Eigen::Vector2d q(cx + (loc.x - search) + dx, cy + (loc.y - search) + dy);
        const Eigen::Vector2d mp = ApplyHomography(*H, q);
        from.emplace_back(float(cx), float(cy));
        to.emplace_back(float(mp.x()), float(mp.y()));
      }
    }
    *matches = static_cast<int>(from.size());
    // The threshold in map pixels: the fine threshold in image pixels times the scale.
    double wz;
    const double s = std::sqrt(std::abs(CalcJacobian(*H, Center(img.f.size()), &wz).determinant()));
    const double thr = cfg.fine_ransac_threshold_px * std::max(s, 0.25);
    Eigen::Matrix3d Hn;
    std::vector<uchar> mask;
    const int need = std::min(cfg.min_inliers, g * g / 2);
    if (!FitHomography(from, to, thr, 2000, need, &Hn, &mask)) {
      return fmt::format("too few correlated templates ({} of {})", *matches, g * g);
    }
    const int n_in = static_cast<int>(std::count(mask.begin(), mask.end(), 1));
    if (n_in < need) {
      return fmt::format("too few consistent templates ({} of {})", n_in, *matches);
    }
    *H = Hn;
    inliers->clear();
    double ss = 0;
    for (size_t i = 0; i < from.size(); ++i) {
      if (!mask[i]) continue;
      Correspondence c;
      c.image_px = {from[i].x, from[i].y};
      c.map_px = {to[i].x, to[i].y};
      ss += (ApplyHomography(Hn, c.image_px) - c.map_px).squaredNorm();
      inliers->push_back(c);
    }
    *rms = std::sqrt(ss / std::max<size_t>(1, inliers->size()));
    return "";
  }

  // ------------------------------------------------------------- checks ---
  // The checks of a solution; *outside_prior (when given) is set when its
  // centre lies beyond the prior's limit and reject_outside_prior is false.
  std::string CheckGeometry(const Eigen::Matrix3d& H, const cv::Size& size,
                            const RegistrationPrior& prior, bool* outside_prior = nullptr) const {
    const Eigen::Vector2d c = Center(size);
    double w;
    const Eigen::Matrix2d J = CalcJacobian(H, c, &w);
    const double det = J.determinant();
    if (!(w > 0) || !std::isfinite(det)) return "degenerate homography";
    if (det <= 0) return "mirrored solution (the homography reverses orientation)";
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(J);
    const double s1 = svd.singularValues()(0), s2 = svd.singularValues()(1);
    if (s1 > cfg.max_anisotropy * s2) {
      return fmt::format("degenerate geometry: anisotropy {:.2f} > {:.2f}", s1 / s2,
                         cfg.max_anisotropy);
    }
    const double s = std::sqrt(det);
    if (s < cfg.min_scale || s > cfg.max_scale) {
      return fmt::format("scale {:.3f} map px per image px outside [{}, {}]", s, cfg.min_scale,
                         cfg.max_scale);
    }
    double smin = s, smax = s;
    for (const Eigen::Vector2d& p :
         {Eigen::Vector2d(0, 0), Eigen::Vector2d(size.width - 1, 0),
          Eigen::Vector2d(0, size.height - 1), Eigen::Vector2d(size.width - 1, size.height - 1)}) {
      double wc;
      const double d = CalcJacobian(H, p, &wc).determinant();
      if (!(wc > 0) || !(d > 0)) return "degenerate homography: the image corners fold over";
      smin = std::min(smin, std::sqrt(d));
      smax = std::max(smax, std::sqrt(d));
    }
    if (smax > cfg.max_scale_variation * smin) {
      return fmt::format("implausible perspective: scale varies {:.2f}x over the image",
                         smax / smin);
    }
    const Eigen::Vector2d m = ApplyHomography(H, c);
    if (prior.has_center) {
      const double d = (m - prior.center_in_map_px).norm();
      const double lim = cfg.prior_sigma_count * prior.center_sigma_px + 2.0;
      if (d > lim && cfg.reject_outside_prior) {
        return fmt::format("inconsistent with the prior: centre {:.1f} px from it (limit {:.1f})",
                           d, lim);
      }
      if (outside_prior != nullptr) *outside_prior = d > lim;
    }
    if (prior.has_homography) {
      double wp;
      const Eigen::Matrix2d Jp = CalcJacobian(prior.H_map_image, c, &wp);
      const double sp = std::sqrt(std::abs(Jp.determinant()));
      if (std::abs(s / sp - 1.0) > cfg.prior_scale_tolerance) {
        return fmt::format("inconsistent with the prior: scale {:.3f} vs {:.3f}", s, sp);
      }
      const double dr = WrapAngle(RotationOf(J) - RotationOf(Jp));
      if (std::abs(dr) > cfg.prior_rotation_tolerance_deg * kDeg) {
        return fmt::format("inconsistent with the prior: rotation differs by {:.1f} deg",
                           dr / kDeg);
      }
    }
    return "";
  }

  // Dense NCC of the image against the map warped into it, over the overlap
  // (both low-passed and halved); *overlap the fraction of the image on the map.
  double CalcDenseNcc(const Normalized& img, const Eigen::Matrix3d& H, double* overlap) {
    cv::Mat warped, valid;
    WarpMapToImage(map.f, H, img.f.size(), &warped, &valid);
    cv::Mat a, b, v;
    const cv::Size half(std::max(8, img.f.cols / 2), std::max(8, img.f.rows / 2));
    cv::resize(img.f, a, half, 0, 0, cv::INTER_AREA);
    cv::resize(warped, b, half, 0, 0, cv::INTER_AREA);
    cv::resize(valid, v, half, 0, 0, cv::INTER_NEAREST);
    cv::GaussianBlur(a, a, cv::Size(0, 0), 1.0);
    cv::GaussianBlur(b, b, cv::Size(0, 0), 1.0);
    cv::erode(v, v, cv::Mat(), cv::Point(-1, -1), 2);
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    int64_t n = 0;
    for (int r = 0; r < a.rows; ++r) {
      const float* pa = a.ptr<float>(r);
      const float* pb = b.ptr<float>(r);
      const uchar* pv = v.ptr<uchar>(r);
      for (int c = 0; c < a.cols; ++c) {
        if (!pv[c]) continue;
        sa += pa[c];
        sb += pb[c];
        saa += double(pa[c]) * pa[c];
        sbb += double(pb[c]) * pb[c];
        sab += double(pa[c]) * pb[c];
        ++n;
      }
    }
    *overlap = double(n) / double(a.total());
    if (n < 64) return 0.0;
    const double ma = sa / n, mb = sb / n;
    const double va = saa / n - ma * ma, vb = sbb / n - mb * mb, cab = sab / n - ma * mb;
    if (!(va > 1e-12 && vb > 1e-12)) return 0.0;
    return cab / std::sqrt(va * vb);
  }

  // ---------------------------------------------------------- one method ---
  RegistrationResult RegisterOne(const Normalized& img, const RegistrationPrior& prior,
                                 RegistrationMethod method) {
    RegistrationResult r;
    r.method = method;
    Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
    std::vector<int> passes;
    std::string why;
    if (method == RegistrationMethod::kNcc) {
      int first = cfg.fine_search_px;
      why = CoarseCorrelation(img, prior, &H, &first);
      passes = {first, std::max(3, first / 3), std::max(2, cfg.fine_search_px / 4)};
      if (passes[1] == passes[2]) passes.erase(passes.begin() + 1);
    } else {
      int inl = 0;
      why = MatchFeatures(method, img, prior, &H, &r.matches, &inl);
      r.inliers = inl;
      passes = {cfg.fine_search_px, std::max(2, cfg.fine_search_px / 4)};
    }
    if (!why.empty()) {
      r.reason = why;
      return r;
    }
    if (std::string g = CheckGeometry(H, img.f.size(), prior); !g.empty()) {
      r.reason = g;
      return r;
    }
    int fine_matches = 0;
    for (int s : passes) {
      why = FinePass(img, s, &H, &fine_matches, &r.correspondences, &r.residual_rms_px);
      if (!why.empty()) {
        r.reason = "fine stage: " + why;
        return r;
      }
    }
    if (method == RegistrationMethod::kNcc) r.matches = fine_matches;
    r.inliers = static_cast<int>(r.correspondences.size());
    r.H_map_image = H;
    if (std::string g = CheckGeometry(H, img.f.size(), prior, &r.outside_prior); !g.empty()) {
      r.reason = g;
      return r;
    }
    double overlap = 0;
    r.score = CalcDenseNcc(img, H, &overlap);
    if (overlap < cfg.min_overlap) {
      r.reason =
          fmt::format("too little overlap with the map ({:.0f} % of the image)", 100 * overlap);
      return r;
    }
    if (r.score < cfg.min_dense_ncc) {
      r.reason = fmt::format("dense check failed: NCC {:.3f} < {:.2f}", r.score, cfg.min_dense_ncc);
      return r;
    }
    r.image_center_in_map_px = ApplyHomography(H, Center(img.f.size()));
    r.status = RegistrationStatus::kOk;
    return r;
  }
};

ImageRegistrar::ImageRegistrar(GrayImage map, RegistrationConfig config)
    : map_(std::move(map)), config_(config) {
  config_.Validate();
  if (map_.width < 16 || map_.height < 16 ||
      map_.pixels.size() != static_cast<size_t>(map_.width) * map_.height) {
    throw DataError("map", "the map image is empty or smaller than 16 x 16 pixels");
  }
  impl_ = std::make_unique<Impl>(config_, map_);
}

ImageRegistrar::~ImageRegistrar() = default;

RegistrationResult ImageRegistrar::Register(const GrayImage& image,
                                            const RegistrationPrior& prior) {
  return Register(image, prior, config_.method);
}

RegistrationResult ImageRegistrar::Register(const GrayImage& image, const RegistrationPrior& prior,
                                            RegistrationMethod method) {
  const auto t0 = std::chrono::steady_clock::now();
  const int threads_before = cv::getNumThreads();
  cv::setNumThreads(config_.threads);
  auto finish = [&](RegistrationResult r) {
    cv::setNumThreads(threads_before);
    r.runtime_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  RegistrationResult fail;
  fail.method = method;
  if (image.width < 16 || image.height < 16 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height) {
    fail.reason = "the image is empty or smaller than 16 x 16 pixels";
    return finish(fail);
  }
  if (impl_->map.contrast < config_.min_contrast) {
    fail.reason = "the map has no texture";
    return finish(fail);
  }
  const Normalized img = Normalize(ToMat(image));
  if (img.contrast < config_.min_contrast) {
    fail.reason = "the image has no texture (blank)";
    return finish(fail);
  }
  if (method != RegistrationMethod::kAuto) return finish(impl_->RegisterOne(img, prior, method));
  std::string reasons;
  for (RegistrationMethod m : {RegistrationMethod::kOrb, RegistrationMethod::kAkaze,
                               RegistrationMethod::kSift, RegistrationMethod::kNcc}) {
    RegistrationResult r = impl_->RegisterOne(img, prior, m);
    if (r.ok()) return finish(r);
    reasons += (reasons.empty() ? "" : "; ") + RegistrationMethodToString(m) + ": " + r.reason;
  }
  fail.reason = reasons;
  return finish(fail);
}

}  // namespace trnsim::trn

#include "render/detail_scene.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/errors.h"
#include "core/frames.h"
#include "core/threads.h"

namespace trnsim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Half width of the square (in the tangent plane at the centre, E/N axes)
// inscribed in a local layer's lat/lon box of half width `half_m` about
// latitude `lat_rad`: the box narrows east-west towards the pole.
double CalcInscribedHalfWidth(double lat_rad, double half_m, double spacing_m) {
  const double r = Ellipsoid::Moon().a();
  const double a = std::abs(lat_rad);
  const double poleward = std::min(a + half_m / r, 0.5 * kPi);
  const double shrink = std::min(1.0, std::cos(poleward) / std::max(std::cos(a), 1e-12));
  return std::max(0.0, 0.995 * half_m * shrink - spacing_m);
}

}  // namespace

DetailScene::DetailScene(const TerrainSource& terrain, const RayCaster& outer,
                         DetailSceneConfig config)
    : terrain_(terrain), outer_(outer), config_(std::move(config)) {
  if (config_.rings < 1 || !(config_.ring_ratio > 1.0) || !(config_.width_ratio > 1.0) ||
      !(config_.margin >= 1.0) || config_.max_posts_per_ring < 16) {
    throw ConfigError("", 0, "detail_scene",
                      "needs rings >= 1, ring_ratio > 1, width_ratio > 1, margin >= 1 and "
                      "max_posts_per_ring >= 16");
  }
}

DetailScene::~DetailScene() = default;

std::vector<SceneLayer> DetailScene::layers() const {
  std::vector<SceneLayer> out;
  for (auto it = rings_.rbegin(); it != rings_.rend(); ++it) {
    for (SceneLayer l : it->scene->layers()) {
      l.layer_id = static_cast<int>(out.size());
      out.push_back(std::move(l));
    }
  }
  return out;
}

DetailScene::Ring DetailScene::BuildRing(int k, double lat_rad, double lon_rad, double half_m,
                                         double spacing_m) const {
  Ring r;
  r.frame = std::make_unique<LandingFrame>(lat_rad, lon_rad);
  std::vector<SceneLayer> layers;
  layers.push_back({"detail_ring_" + std::to_string(k),
                    MakeLocalLayerGrid(*r.frame, LocalLayerSpec{half_m, spacing_m}), 0});
  EmbreeSceneConfig sc = config_.scene;
  sc.quiet = true;
  r.scene = std::make_unique<EmbreeScene>(terrain_, std::move(layers), sc);
  r.half_m = half_m;
  r.spacing_m = spacing_m;
  r.inner_half_m = CalcInscribedHalfWidth(lat_rad, half_m, spacing_m);
  return r;
}

bool DetailScene::Prepare(const DetailView& view) {
  if (!std::isfinite(view.lat_rad) || !std::isfinite(view.lon_rad) || !(view.half_width_m > 0.0) ||
      !(view.spacing_m > 0.0)) {
    return false;
  }
  const Ellipsoid& ell = Ellipsoid::Moon();
  const Eigen::Vector3d q_M = ell.CalcCartesian({view.lat_rad, view.lon_rad, 0.0});
  // Offset [m] of the view's centre from ring k's centre (the larger of |E|, |N|).
  auto offset = [&](const Ring& r) {
    const Eigen::Vector3d p = r.frame->ToL(q_M);
    return std::max(std::abs(p.x()), std::abs(p.y()));
  };
  if (!rings_.empty()) {
    const Ring& r0 = rings_.front();
    const bool inside = offset(r0) + view.half_width_m <= r0.inner_half_m;
    const bool fine_enough = r0.spacing_m <= view.spacing_m * (1.0 + 1e-9);
    const bool not_too_fine = r0.spacing_m >= 0.5 * view.spacing_m;
    if (inside && fine_enough && not_too_fine) {
      ++stats_.reuses;
      return false;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const double half0 = config_.margin * view.half_width_m;
  double spacing0 = view.spacing_m;
  const double max_side = std::sqrt(static_cast<double>(config_.max_posts_per_ring)) - 2.0;
  const bool coarsened = 2.0 * half0 / spacing0 > max_side;
  if (coarsened) {
    spacing0 = 2.0 * half0 / max_side;
    ++stats_.coarsened;
    if (!warned_coarsened_) {
      warned_coarsened_ = true;
      spdlog::warn(
          "detail scene: a {:.0f} m footprint at {:.3f} m posts needs more than {} posts; "
          "its posts are {:.3f} m (further cases at debug level)",
          2.0 * view.half_width_m, view.spacing_m, config_.max_posts_per_ring, spacing0);
    } else {
      spdlog::debug("detail scene: posts coarsened from {:.3f} m to {:.3f} m", view.spacing_m,
                    spacing0);
    }
  }
  // The rings this view asks for. They stop short of the pole (a lat/lon box
  // cannot hold it); the outer caster covers what they leave.
  const double max_half =
      std::max(0.0, (0.5 * kPi - std::abs(view.lat_rad)) * ell.a() - 4.0 * spacing0) / 1.05;
  std::vector<std::pair<double, double>> asked;  // (half width, spacing) per ring
  double half = std::min(half0, max_half), spacing = spacing0, last_half = 0.0;
  for (int k = 0; k < config_.rings && half > std::max(last_half, 2.0 * spacing); ++k) {
    asked.emplace_back(half, spacing);
    last_half = half;
    half = std::min(half * config_.width_ratio, max_half);
    spacing *= config_.ring_ratio;
  }
  if (asked.empty()) {  // at the pole itself: the outer caster alone
    rings_.clear();
    return false;
  }
  std::vector<Ring> rings;
  int64_t posts_built = 0;
  std::string kept;
  for (size_t k = 0; k < asked.size(); ++k) {
    const auto [h, s] = asked[k];
    if (k > 0 && k < rings_.size()) {
      // An outer ring serves while it covers the new inner ring and half the
      // width asked of it, at a spacing within 2x of the one asked.
      Ring& old = rings_[k];
      const double cover = std::max(0.5 * h, asked[k - 1].first);
      if (offset(old) + cover <= old.inner_half_m && old.spacing_m <= 2.0 * s * (1.0 + 1e-9) &&
          old.spacing_m >= 0.5 * s) {
        rings.push_back(std::move(old));
        ++stats_.outer_reuses;
        kept += " " + std::to_string(k);
        continue;
      }
    }
    rings.push_back(BuildRing(static_cast<int>(k), view.lat_rad, view.lon_rad, h, s));
    posts_built += rings.back().scene->stats().posts;
    if (k > 0) ++stats_.outer_builds;
  }
  rings_ = std::move(rings);
  stats_.spacing_m = spacing0;
  stats_.half_width_m = rings_.front().half_m;
  ring0_ = {view.lat_rad, view.lon_rad, stats_.half_width_m, spacing0};
  stats_.posts = 0;
  for (const Ring& r : rings_) stats_.posts += r.scene->stats().posts;
  stats_.posts_built += posts_built;
  stats_.last_build_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.build_time_s += stats_.last_build_time_s;
  ++stats_.builds;
  spdlog::debug(
      "detail scene {}: ({:.5f}, {:.5f}) deg, {:.0f} m at {:.3f} m posts, {} posts built{}, "
      "{:.3f} s",
      stats_.builds, view.lat_rad * kRadToDeg, view.lon_rad * kRadToDeg, 2.0 * stats_.half_width_m,
      spacing0, posts_built, kept.empty() ? "" : ", rings" + kept + " kept",
      stats_.last_build_time_s);
  return true;
}

void DetailScene::CalcPrismSpan(const Ring& ring, const Ray& ray, double* t_in,
                                double* t_out) const {
  const Eigen::Vector3d o = ring.frame->ToL(ray.origin_M);
  const Eigen::Vector3d d = ring.frame->R_ML().transpose() * ray.dir_M;
  const double w = ring.inner_half_m;
  double lo = 0.0, hi = kInf;
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (std::abs(o[a]) > w) {
        *t_in = 1.0;
        *t_out = 0.0;
        return;
      }
      continue;
    }
    double t1 = (-w - o[a]) / d[a], t2 = (w - o[a]) / d[a];
    if (t1 > t2) std::swap(t1, t2);
    lo = std::max(lo, t1);
    hi = std::min(hi, t2);
  }
  *t_in = lo;
  *t_out = hi;
}

template <typename Add>
void DetailScene::AddOuterSegments(const Ring& ring, const Ray& r, double end,
                                   const Add& add) const {
  double t_in = 0.0, t_out = 0.0;
  CalcPrismSpan(ring, r, &t_in, &t_out);
  if (t_in > t_out || t_in >= r.max_range_m) {  // never inside the prism
    add(r, 0.0);
    return;
  }
  if (t_in > 0.0) {  // before it enters
    Ray pre = r;
    pre.max_range_m = t_in;
    add(pre, 0.0);
  }
  if (t_out < end) {  // after it leaves, up to `end`
    Ray post = r;
    post.origin_M = r.origin_M + t_out * r.dir_M;
    post.max_range_m = end - t_out;
    add(post, t_out);
  }
}

void DetailScene::CastFrom(size_t k, std::span<const Ray> rays, std::span<RayHit> hits,
                           NormalDetail detail) const {
  if (k == rings_.size()) {
    outer_.CastRayBatch(rays, hits, detail);
    return;
  }
  const Ring& ring = rings_[k];
  ring.scene->CastRayBatch(rays, hits, detail);
  // The parts of each ray outside this ring's prism, on the rings outside it.
  std::vector<Ray> seg;
  std::vector<size_t> owner;
  std::vector<double> offset;
  seg.reserve(rays.size() / 4 + 16);
  for (size_t i = 0; i < rays.size(); ++i) {
    // After the prism, only up to this ring's hit.
    const double end =
        hits[i].hit ? std::min(rays[i].max_range_m, hits[i].range_m) : rays[i].max_range_m;
    AddOuterSegments(ring, rays[i], end, [&](const Ray& r, double t0) {
      seg.push_back(r);
      owner.push_back(i);
      offset.push_back(t0);
    });
  }
  if (seg.empty()) return;
  std::vector<RayHit> seg_hits(seg.size());
  CastFrom(k + 1, seg, seg_hits, detail);
  for (size_t j = 0; j < seg.size(); ++j) {
    if (!seg_hits[j].hit) continue;
    RayHit& h = hits[owner[j]];
    const double r = seg_hits[j].range_m + offset[j];
    if (!h.hit || r < h.range_m) {
      h = seg_hits[j];
      h.range_m = r;
    }
  }
}

void DetailScene::OccludedFrom(size_t k, std::span<const Ray> rays,
                               std::span<uint8_t> occluded) const {
  if (k == rings_.size()) {
    outer_.CalcOccludedBatch(rays, occluded);
    return;
  }
  const Ring& ring = rings_[k];
  ring.scene->CalcOccludedBatch(rays, occluded);
  std::vector<Ray> seg;
  std::vector<size_t> owner;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (occluded[i]) continue;
    AddOuterSegments(ring, rays[i], rays[i].max_range_m, [&](const Ray& r, double /*t0*/) {
      seg.push_back(r);
      owner.push_back(i);
    });
  }
  if (seg.empty()) return;
  std::vector<uint8_t> seg_occ(seg.size(), 0);
  OccludedFrom(k + 1, seg, seg_occ);
  for (size_t j = 0; j < seg.size(); ++j) {
    if (seg_occ[j]) occluded[owner[j]] = 1;
  }
}

void DetailScene::CastRayBatch(std::span<const Ray> rays, std::span<RayHit> hits,
                               NormalDetail detail) const {
  TRNSIM_DEMAND(hits.size() == rays.size());
  CastFrom(0, rays, hits, detail);
}

void DetailScene::CalcOccludedBatch(std::span<const Ray> rays, std::span<uint8_t> occluded) const {
  TRNSIM_DEMAND(occluded.size() == rays.size());
  OccludedFrom(0, rays, occluded);
}

RayHit DetailScene::CastRay(const Ray& ray) const {
  RayHit hit;
  const double n = ray.dir_M.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return hit;
  Ray r = ray;
  r.dir_M /= n;
  CastRayBatch(std::span<const Ray>(&r, 1), std::span<RayHit>(&hit, 1), NormalDetail::kGeometric);
  return hit;
}

void DetailScene::CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits) const {
  hits->resize(rays.size());
  constexpr int kChunk = 1024;
  const int chunks = static_cast<int>((rays.size() + kChunk - 1) / kChunk);
  std::vector<Ray> unit(rays);
  for (Ray& r : unit) {
    const double n = r.dir_M.norm();
    if (n > 0.0 && std::isfinite(n)) r.dir_M /= n;
  }
  ParallelFor(chunks, std::max(1, config_.scene.num_threads), [&](int c) {
    const size_t b = static_cast<size_t>(c) * kChunk;
    const size_t n = std::min<size_t>(kChunk, rays.size() - b);
    CastRayBatch(std::span<const Ray>(unit).subspan(b, n), std::span<RayHit>(*hits).subspan(b, n),
                 NormalDetail::kGeometric);
  });
}

DetailView CalcSensorDetailView(const Eigen::Matrix3d& R_MS, const Eigen::Vector3d& p_MS_M,
                                double fov_x_rad, double fov_y_rad, int width_px, int height_px,
                                const RayCaster& caster, double finest_m) {
  DetailView v;
  v.lat_rad = v.lon_rad = v.half_width_m = v.spacing_m = std::numeric_limits<double>::quiet_NaN();
  const Ellipsoid& ell = Ellipsoid::Moon();
  Ray ray;
  ray.origin_M = p_MS_M;
  ray.dir_M = R_MS.col(2).normalized();
  RayHit hit = caster.CastRay(ray);
  if (!hit.hit) {  // the vertical below the sensor
    const Geodetic g = ell.CalcGeodetic(p_MS_M);
    ray.dir_M = -(ell.CalcRotationEnu(g.lat_rad, g.lon_rad).col(2));
    hit = caster.CastRay(ray);
    if (!hit.hit) return v;
  }
  const double range = hit.range_m;
  const Geodetic gc = ell.CalcGeodetic(hit.p_MQ_M);
  const Eigen::Matrix3d R_ME = ell.CalcRotationEnu(gc.lat_rad, gc.lon_rad);
  const Eigen::Vector3d up = R_ME.col(2);
  // The corners' rays on the tangent plane at the boresight's ground point.
  const double tx = std::tan(0.5 * fov_x_rad), ty = std::tan(0.5 * fov_y_rad);
  double half = 0.0;
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      const Eigen::Vector3d d = (R_MS * Eigen::Vector3d(sx * tx, sy * ty, 1.0)).normalized();
      const double den = d.dot(up);
      double t = 10.0 * range;  // towards the horizon: capped
      if (den < -1e-6) t = std::min(t, (hit.p_MQ_M - p_MS_M).dot(up) / den);
      const Eigen::Vector3d q = R_ME.transpose() * (p_MS_M + t * d - hit.p_MQ_M);
      half = std::max({half, std::abs(q.x()), std::abs(q.y())});
    }
  }
  const double ifov = std::min(2.0 * tx / width_px, 2.0 * ty / height_px);
  v.lat_rad = gc.lat_rad;
  v.lon_rad = gc.lon_rad;
  v.half_width_m = std::max(half, 1e-3);
  v.spacing_m = std::max(finest_m, 0.5 * range * ifov);
  return v;
}

}  // namespace trnsim

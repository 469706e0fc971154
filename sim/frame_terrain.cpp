#include "sim/frame_terrain.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "core/errors.h"
#include "env/terrain_stack.h"
#include "env/world_detail.h"

namespace trnsim {

const RayCaster& FrameTerrain::Prepare(const ModelContext& ctx, const Eigen::Matrix3d& R_MS,
                                       const Eigen::Vector3d& p_MS_M, double fov_x_rad,
                                       double fov_y_rad, int width_px, int height_px) {
  TRNSIM_DEMAND(ctx.ray_caster != nullptr && ctx.terrain != nullptr);
  if (ctx.frame_scene == nullptr) return *ctx.ray_caster;
  if (!scene_) scene_ = std::make_unique<DetailScene>(*ctx.terrain, *ctx.frame_scene, config_);
  scene_->Prepare(CalcSensorDetailView(R_MS, p_MS_M, fov_x_rad, fov_y_rad, width_px, height_px,
                                       *scene_, ctx.terrain->resolution_m()));
  return *scene_;
}

const RayCaster& FrameTerrain::PrepareCamera(const ModelContext& ctx, const Pose& X_MC,
                                             const CameraConfig& camera) {
  const CameraIntrinsics k = CalcIntrinsics(camera);
  return Prepare(ctx, X_MC.linear(), X_MC.translation(), 2.0 * std::atan(0.5 * k.width / k.fx),
                 2.0 * std::atan(0.5 * k.height / k.fy), k.width, k.height);
}

bool FrameTerrain::UpdateAlbedo(const TerrainSource& terrain, const LandingFrame& L,
                                double normal_albedo, AlbedoMap* map) {
  if (!scene_ || scene_->stats().builds == 0) return !map->empty();
  if (albedo_builds_ == scene_->stats().builds) return !map->empty();
  albedo_builds_ = scene_->stats().builds;
  const DetailView& v = scene_->ring0();
  return FillWorldAlbedo(terrain, L, v.lat_rad, v.lon_rad, v.half_width_m, v.spacing_m,
                         normal_albedo, map);
}

bool FillWorldAlbedo(const TerrainSource& terrain, const LandingFrame& L, double lat_rad,
                     double lon_rad, double half_width_m, double spacing_m, double normal_albedo,
                     AlbedoMap* map) {
  std::vector<const WorldDetail*> worlds;
  if (const auto* w = dynamic_cast<const WorldDetailTerrain*>(&terrain))
    worlds.push_back(&w->detail());
  if (const auto* stack = dynamic_cast<const TerrainStack*>(&terrain)) {
    for (int i = 0; i < stack->num_layers(); ++i) {
      if (const auto* w = dynamic_cast<const WorldDetailTerrain*>(&stack->layer(i))) {
        worlds.push_back(&w->detail());
      }
    }
  }
  if (worlds.empty() || !(half_width_m > 0) || !(spacing_m > 0)) return false;
  const auto t0 = std::chrono::steady_clock::now();
  // The square's corners in L: its box there.
  const Ellipsoid& e = L.ellipsoid();
  const Eigen::Vector3d c_M = e.CalcCartesian({lat_rad, lon_rad, 0.0});
  const Eigen::Matrix3d R_ME = e.CalcRotationEnu(lat_rad, lon_rad);
  double e0 = 1e300, e1 = -1e300, n0 = 1e300, n1 = -1e300;
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      const Eigen::Vector3d p =
          L.ToL(c_M + R_ME * Eigen::Vector3d(sx * half_width_m, sy * half_width_m, 0.0));
      e0 = std::min(e0, p.x());
      e1 = std::max(e1, p.x());
      n0 = std::min(n0, p.y());
      n1 = std::max(n1, p.y());
    }
  }
  constexpr int kMaxSide = 1024;
  const double s = std::max({spacing_m, (e1 - e0) / (kMaxSide - 1), (n1 - n0) / (kMaxSide - 1)});
  AlbedoMap m;
  m.east0_m = e0;
  m.north0_m = n0;
  m.spacing_m = s;
  m.cols = std::max(2, static_cast<int>(std::ceil((e1 - e0) / s)) + 1);
  m.rows = std::max(2, static_cast<int>(std::ceil((n1 - n0) / s)) + 1);
  m.values.assign(static_cast<size_t>(m.cols) * m.rows, static_cast<float>(normal_albedo));
  std::vector<float> f(m.values.size());
  for (const WorldDetail* w : worlds) {
    // The grid's posts in the detail's plane: affine over a frame's extent.
    auto plane = [&](double c, double r) {
      const Geodetic g = L.GeodeticOfL(Eigen::Vector3d(e0 + c * s, n0 + r * s, 0.0));
      return w->projection().Forward(g.lat_rad, g.lon_rad);
    };
    const Eigen::Vector2d p00 = plane(0, 0), p10 = plane(m.cols - 1, 0), p01 = plane(0, m.rows - 1);
    Eigen::Matrix<double, 2, 3> A;
    A.col(0) = (p10 - p00) / (m.cols - 1);
    A.col(1) = (p01 - p00) / (m.rows - 1);
    A.col(2) = p00;
    w->CalcAlbedoFactors(A, m.cols, m.rows, s, f.data());
    for (size_t k = 0; k < f.size(); ++k) m.values[k] *= f[k];
  }
  spdlog::debug("albedo map: {} x {} posts at {:.3f} m, {:.3f} s", m.cols, m.rows, s,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  *map = std::move(m);
  return true;
}

}  // namespace trnsim

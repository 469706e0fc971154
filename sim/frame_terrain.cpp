#include "sim/frame_terrain.h"

#include "core/errors.h"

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

}  // namespace trnsim

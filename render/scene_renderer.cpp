#include "render/scene_renderer.h"

#include <cmath>

#include "core/errors.h"

namespace trnsim {

void RenderView::Validate() const {
  if (width <= 0 || height <= 0) {
    throw ConfigError("", 0, width <= 0 ? "width" : "height", "image width and height must be > 0");
  }
  if (!(std::isfinite(fx) && fx > 0.0 && std::isfinite(fy) && fy > 0.0)) {
    throw ConfigError("", 0, "fx", "focal lengths fx, fy must be finite and > 0");
  }
  if (!(std::isfinite(cx) && std::isfinite(cy))) {
    throw ConfigError("", 0, "cx", "principal point must be finite");
  }
  if (!(near_m > 0.0)) throw ConfigError("", 0, "near_m", "must be > 0");
  if (!X_MC.matrix().allFinite())
    throw ConfigError("", 0, "pose", "camera pose X_MC is not finite");
}

Eigen::Vector3d RenderView::CalcRayDirection_C(double u, double v) const {
  return Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0).normalized();
}

Pose MakeViewPoseInL(const Eigen::Vector3d& p_LC_L, double roll_rad, double pitch_rad,
                     double yaw_rad) {
  Eigen::Matrix3d R_LN;
  R_LN.col(0) = Eigen::Vector3d::UnitX();
  R_LN.col(1) = -Eigen::Vector3d::UnitY();
  R_LN.col(2) = -Eigen::Vector3d::UnitZ();
  return MakePose(RotationFromRollPitchYaw(roll_rad, pitch_rad, yaw_rad) * R_LN, p_LC_L);
}

int RenderedImage::CountValid() const {
  int n = 0;
  for (float d : depth_m) n += std::isfinite(d) ? 1 : 0;
  return n;
}

int RenderedImage::CountLit() const {
  int n = 0;
  for (size_t i = 0; i < depth_m.size(); ++i) {
    n += (std::isfinite(depth_m[i]) && visibility[i] > 0.5f) ? 1 : 0;
  }
  return n;
}

}  // namespace trnsim

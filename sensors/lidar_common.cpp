#include "sensors/lidar_common.h"

#include <fmt/format.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

namespace trnsim {

Pose MountingConfig::X_BS() const {
  return MakePose(RotationFromRollPitchYaw(rpy_rad[0], rpy_rad[1], rpy_rad[2]), p_BS_B);
}

MountingConfig LoadMountingConfig(const ConfigNode& node) {
  MountingConfig m;
  node.Read("position_m", &m.p_BS_B);
  Eigen::Vector3d rpy_deg = m.rpy_rad * kRadToDeg;
  node.Read("rpy_deg", &rpy_deg);
  if (!m.p_BS_B.allFinite()) node.Fail("position_m", "must be finite");
  if (!rpy_deg.allFinite() || rpy_deg.cwiseAbs().maxCoeff() > 360.0) {
    node.Fail("rpy_deg", "angles must be finite and within [-360, 360] deg");
  }
  m.rpy_rad = rpy_deg * kDegToRad;
  // +z_B is the thrust axis, up at touchdown: a boresight (+z_S) with a
  // component along it looks at the sky for the whole final descent.
  if (node.Has("rpy_deg")) {
    const Eigen::Vector3d boresight_B = m.X_BS().linear() * Eigen::Vector3d::UnitZ();
    if (boresight_B.z() > 1e-9) {
      node.Fail("rpy_deg",
                fmt::format("points the boresight {:.1f} deg from +z_B (the thrust axis, up at "
                            "touchdown): the sensor would look at the sky (roll 180 looks down)",
                            std::acos(std::clamp(boresight_B.z(), -1.0, 1.0)) * kRadToDeg));
    }
  }
  node.Finish();
  return m;
}

Eigen::Vector3d BeamDirectionS(double az, double off) {
  return {std::sin(off) * std::cos(az), std::sin(off) * std::sin(az), std::cos(off)};
}

std::vector<Eigen::Vector3d> LoadBeams(const ConfigNode& node, std::string_view key) {
  std::vector<Eigen::Vector3d> beams;
  const std::vector<ConfigNode> list = node.Sequence(key);
  if (list.empty()) node.Fail(key, "needs at least one beam");
  for (const ConfigNode& b : list) {
    double az = 0.0, off = 0.0;
    b.ReadDegreesRequired("azimuth_deg", &az);
    b.ReadDegreesRequired("off_boresight_deg", &off);
    b.CheckRange("azimuth_deg", az * kRadToDeg, -360.0, 360.0);
    b.CheckRange("off_boresight_deg", off * kRadToDeg, 0.0, 90.0, false, /*hi_open=*/true);
    b.Finish();
    beams.push_back(BeamDirectionS(az, off));
  }
  return beams;
}

Pose BodyMotion::CalcX_MB(double dt_s) const {
  Eigen::Matrix3d R = truth.R_MB;
  const double wn = w_MB_M.norm();
  if (wn > 0.0 && dt_s != 0.0) {
    R = Eigen::AngleAxisd(wn * dt_s, w_MB_M / wn).toRotationMatrix() * truth.R_MB;
  }
  return MakePose(R, truth.p_MB_M + truth.v_MB_M * dt_s);
}

Eigen::Vector3d BodyMotion::CalcVelocityOfPoint(const Eigen::Vector3d& p_BS_B, double dt_s) const {
  const Pose X = CalcX_MB(dt_s);
  return truth.v_MB_M + w_MB_M.cross(X.linear() * p_BS_B);
}

}  // namespace trnsim

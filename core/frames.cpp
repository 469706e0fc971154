#include "core/frames.h"

#include <fmt/format.h>

#include <cmath>

namespace trnsim {

Eigen::Matrix3d RotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}

Eigen::Matrix3d RotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}

Eigen::Matrix3d RotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Eigen::Matrix3d RotationFromRollPitchYaw(double roll, double pitch, double yaw) {
  return RotZ(yaw) * RotY(pitch) * RotX(roll);
}

Pose MakePose(const Eigen::Matrix3d& R_AB, const Eigen::Vector3d& p_AB_A) {
  Pose X = Pose::Identity();
  X.linear() = R_AB;
  X.translation() = p_AB_A;
  return X;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d S;
  S << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return S;
}

std::string DescribePoseProblem(const Pose& X) {
  if (!X.matrix().allFinite()) return "has a non-finite entry";
  const Eigen::Matrix3d R = X.linear();
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-6)
    return fmt::format("rotation is not orthonormal (R^T R differs from I by {:.3g})", off);
  if (R.determinant() < 0) return "rotation is a reflection (det R = -1)";
  return "";
}

}  // namespace trnsim

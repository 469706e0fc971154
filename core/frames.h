#pragma once
// Frames and transforms on Eigen, with monogram names.
//
// Rotation convention (stated once, used everywhere): rotations are active and
// R_AB maps coordinates expressed in frame B to coordinates expressed in frame A:
// v_A = R_AB * v_B. Quaternions are Hamilton (Eigen's). A pose X_AB (an
// Eigen::Isometry3d) holds R_AB and p_AB_A, so p_AQ_A = X_AB * p_BQ_B.
//
// Frames of trnsim (DESIGN.md): I inertial, M Moon-fixed, L landing (ENU at the
// site), B body, S sensor, C camera (x right, y down, z along the optical axis).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace trnsim {

using Pose = Eigen::Isometry3d;

/// Rotation matrices R_AB for a frame B rotated by `angle` about A's x, y, z axis.
Eigen::Matrix3d RotX(double angle_rad);
Eigen::Matrix3d RotY(double angle_rad);
Eigen::Matrix3d RotZ(double angle_rad);

/// R_AB from intrinsic z-y'-x'' (yaw, pitch, roll) angles: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d RotationFromRollPitchYaw(double roll_rad, double pitch_rad, double yaw_rad);

/// Pose from rotation and translation.
Pose MakePose(const Eigen::Matrix3d& R_AB, const Eigen::Vector3d& p_AB_A);

/// Why X is not a rigid pose (a non-finite entry, a rotation part that is
/// not orthonormal to 1e-6 or is a reflection), or "" when it is one.
std::string DescribePoseProblem(const Pose& X);

/// Skew-symmetric matrix such that Skew(a) * b = a.cross(b).
Eigen::Matrix3d Skew(const Eigen::Vector3d& a);

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;

}  // namespace trnsim

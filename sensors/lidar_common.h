#pragma once
// Pieces shared by the LIDAR sensors: the mounting X_BS of a
// sensor on the body, beam directions in the sensor frame S, and the pose of S
// along a short stretch of trajectory (for per-pixel / per-beam timestamps).
//
// Sensor frame S: +z is the boresight; for imaging sensors +x is the image
// column direction and +y the row direction (x right, y down, like the camera
// frame C). Mounting YAML (all optional):
//   mounting:
//     position_m: [x, y, z]      # p_BS_B, the sensor's origin in B
//     rpy_deg: [roll, pitch, yaw]  # R_BS = Rz(yaw) Ry(pitch) Rx(roll) (core/frames.h)
// Beams YAML: a list of {azimuth_deg, off_boresight_deg}; the unit direction in
// S is (sin(off) cos(az), sin(off) sin(az), cos(off)).
//
// Rotation convention: core/frames.h (R_AB maps B-coordinates to A).

#include <Eigen/Core>

#include <vector>

#include "core/config.h"
#include "core/frames.h"
#include "core/state.h"

namespace trnsim {

struct MountingConfig {
  Eigen::Vector3d p_BS_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();
  Pose X_BS() const;
};

/// Reads position_m and rpy_deg from `node` (the `mounting` mapping) and Finish()es it.
MountingConfig LoadMountingConfig(const ConfigNode& node);

/// Beam direction in S from azimuth and off-boresight angles [rad].
Eigen::Vector3d BeamDirectionS(double azimuth_rad, double off_boresight_rad);

/// Reads a list of beams (each {azimuth_deg, off_boresight_deg}, both required)
/// under `key`; ConfigError when the list is empty or an angle is out of range
/// (off-boresight in [0, 90) deg).
std::vector<Eigen::Vector3d> LoadBeams(const ConfigNode& node, std::string_view key);

/// The motion of the body over a short interval, for timestamps within a
/// frame: position advances with v_MB_M, attitude with w_MB_M (angular
/// velocity of B in M, expressed in M), both held constant.
struct BodyMotion {
  KinematicState truth;                              ///< at truth.t
  Eigen::Vector3d w_MB_M = Eigen::Vector3d::Zero();  ///< [rad/s]
  /// X_MB at truth.t + dt_s.
  Pose CalcX_MB(double dt_s) const;
  /// Velocity of the point S (fixed on B at p_BS_B) relative to M, in M.
  Eigen::Vector3d CalcVelocityOfPoint(const Eigen::Vector3d& p_BS_B, double dt_s) const;
};

}  // namespace trnsim

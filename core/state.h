#pragma once
// The vehicle's kinematic state as the truth model and the sensors see it.

#include <Eigen/Core>

#include "core/sim_time.h"

namespace trnsim {

/// Truth state of the vehicle body B relative to the Moon-fixed frame M.
struct KinematicState {
  SimTime t;
  Eigen::Vector3d p_MB_M = Eigen::Vector3d::Zero();  ///< position [m]
  Eigen::Vector3d v_MB_M = Eigen::Vector3d::Zero();  ///< velocity relative to M, in M [m/s]
  Eigen::Matrix3d R_MB =
      Eigen::Matrix3d::Identity();  ///< attitude (3DOF: from the thrust direction)
};

}  // namespace trnsim

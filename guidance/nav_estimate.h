#pragma once
// What guidance knows about the vehicle: the navigation estimate. In
// `perfect_nav` mode (a scenario switch) the simulator copies truth into it;
// the navigation filter (nav/, not built yet) will fill it from measurements.
// Guidance reads only this struct, never truth.

#include <Eigen/Core>

#include "core/sim_time.h"

namespace trnsim {

struct NavEstimate {
  SimTime t;
  double t_s = 0.0;  ///< exact time [s] (events fall between microseconds)
  Eigen::Vector3d p_MB_M = Eigen::Vector3d::Zero();  ///< position in M [m]
  Eigen::Vector3d v_MB_M = Eigen::Vector3d::Zero();  ///< velocity relative to M, in M [m/s]
  double mass_kg = 0.0;
};

}  // namespace trnsim

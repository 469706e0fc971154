#pragma once
// The IMU (sensors/imu.h) as a scheduled model of a run, sampled from the
// integrator's dense output (ModelSampling::kDenseOutput), so its 100 Hz
// never cuts the integration steps.
//
// Scenario block (under `sensors:`):
//   imu:
//     type: imu                      # the key's name is the default type
//     sensor: ../sensors/imu.yaml    # sensors/imu.h keys (optional: the defaults)
//     rate_hz: 100                   # overrides the YAML's rate
//     phases: [braking, approach, vertical_descent]   # default
// Truth fed to the IMU: the specific force thrust / mass along the thrust
// axis, in B, and the angular rate of B relative to I, from the change of
// R_IB = R_IM(t) R_MB between consecutive samples (the mean rate over the
// interval, which is what a rate-integrating gyro measures; the 3DOF attitude
// turns with the thrust axis and the velocity).
// Output: sensors/<name>.csv, streamed:
//   t_s,dt_s,truth_f{x,y,z}_B_mps2,measured_f{x,y,z}_B_mps2,
//   truth_w{x,y,z}_IB_B_radps,measured_w{x,y,z}_IB_B_radps,
//   accel_bias_{x,y,z}_mps2,gyro_bias_{x,y,z}_radps   (truth: turn-on bias plus drift)
// Random stream: the model's name.

#include "sim/scheduler.h"

namespace trnsim {

/// Registers the "imu" model type.
void RegisterImuModel(ScheduledModelRegistry* registry);

}  // namespace trnsim

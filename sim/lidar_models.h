#pragma once
// The LIDAR sensors as scheduled models of a run (sim/scheduler.h).
//
// Scenario blocks (under `sensors:`; sensor YAML paths relative to the scenario):
//   hazard_lidar:
//     type: flash_lidar
//     sensor: ../sensors/flash_lidar.yaml  # sensors/flash_lidar.h keys
//     rate_hz: 1                # frames per second recorded (overrides the YAML's rate)
//     phases: [approach]        # default
//     max_height_m: 2000        # frames only below this height above the terrain
//     max_frames: 200           # at most this many frames are kept
//     pointing: nadir           # nadir (default) | body | gimbal
//     gimbal: {grid: [3, 3], spacing_m: 38, aim_en_m: [0, 0]}  # pointing: gimbal only
//     times_s: [600, 640]       # optional: only the first tick at or after each time
//     output_dir: lidar/hazard_lidar   # relative to the run folder (default lidar/<name>)
//   ndl:
//     type: ndl
//     sensor: ../sensors/ndl.yaml
//     phases: [braking, approach, vertical_descent]
//   laser_altimeter:
//     type: laser_altimeter
//     sensor: ../sensors/laser_altimeter.yaml
//     phases: [braking, approach, vertical_descent]
// Pointing: `body` places S with the YAML's mounting X_BS on the truth attitude
// R_MB (+z_B along the thrust, sim/flight.cpp); `nadir` (default for the
// flash LIDAR, as the camera does: the 3DOF attitude is a thrust direction,
// not a sensor attitude) looks along the local vertical at the vehicle with
// image x East (the offline frame's all-zero pose, apps/cmd_lidar.cpp), and
// uses only the mounting's position; `gimbal` steps the boresight over the
// scan's aim points around the site, one per frame (sensors/lidar_gimbal.h;
// data/sensors/hazard_lidar.yaml is the narrow-field hazard LIDAR for it).
// Outputs (Finish): flash LIDAR frames in OUTPUT_DIR/frame_NNNN/ (range.tif,
// cloud_S.pcd, cloud_M.pcd, frame.json, ...; sensors/lidar_io.h) indexed by
// sensors/<name>.csv (frame, t_s, valid_pixels, height_m); the NDL and laser
// altimeter log sensors/<name>.csv with truth and measured values per beam.
// Random streams: the model's name (RngStreams::Stream(name)).

#include "sim/scheduler.h"

namespace trnsim {

/// Registers the "flash_lidar", "ndl" and "laser_altimeter" model types.
void RegisterLidarModels(ScheduledModelRegistry* registry);

}  // namespace trnsim

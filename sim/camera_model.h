#pragma once
// The camera as a scheduled model of a run (sim/scheduler.h): frames at the
// camera's rate_hz in the configured phases, written at the end of the flight
// to images/<name>_NNNNNN.{png,tif} (+ _depth.tif and .json sidecars) and
// indexed in sensors/<name>.csv (t_s, valid, flag, lit and valid pixels).
//
// Scenario block (under `sensors:`):
// clang-format off
//   nav_camera:
//     type: camera
//     camera: ../sensors/nav_camera.yaml   # camera YAML (sensors/camera.h), relative to the scenario
//     phases: [braking, approach]          # default
//     max_height_m: 8000                   # frames only below this height above the terrain
//     sun_azimuth_deg: 90                  # the scene's sun at the site
//     sun_elevation_deg: 20
//     rate_hz: 0.5                         # overrides the camera YAML's rate
// clang-format on
// Pointing: the camera looks along the local vertical (nadir) at the
// vehicle's position, image x East, turned by the camera's mounting rpy_deg
// (the 3DOF truth attitude is a thrust direction, not a camera attitude).
// Rendering: the camera YAML's `renderer` (egl | raycast | auto, chosen once
// per run and logged). raycast casts through the run's Embree scene (the
// models' ray caster), one renderer for the whole run. egl draws a terrain
// mesh centred on the vehicle's
// nadir point; the mesh is rebuilt when the nadir point leaves the middle half
// of the mesh or the height changes by more than a factor of two, with posts
// no finer than the footprint of a pixel at that height.

#include "sim/scheduler.h"

namespace trnsim {

/// Registers the "camera" model type.
void RegisterCameraModel(ScheduledModelRegistry* registry);

}  // namespace trnsim

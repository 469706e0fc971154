#pragma once
// Terrain-relative navigation as a scheduled model of a run (sim/scheduler.h):
// at its rate, in its phases and height band, it renders a frame of its
// camera (ray cast on the run's Embree scene, looking nadir like the camera
// model), registers it against the onboard map database (trn/position_fix.h)
// from a prior pose, publishes a TrnFixMeasurement and writes a row of
// sensors/<name>.csv:
//   t_s,status,method,fix_e_m,fix_n_m,fix_u_m,truth_e_m,truth_n_m,truth_u_m,
//   sigma_e_m,sigma_n_m,sigma_u_m,inliers,score,runtime_ms,prior_offset_sigma
// (camera position in L; truth from this model's truth side, never given to
// the registration; prior_offset_sigma the fix's horizontal distance from
// the prior over the prior's 1-sigma; status ok, outside_prior or failed).
//
// The prior: the pose TRN starts from (the attitude is known onboard, 3DOF:
// a nadir camera). `prior: navigation` (the default): the flight software's
// latest navigation estimate, propagated with its velocity to the frame time,
// plus the camera's offset; its 1-sigma (search radius and consistency gate)
// is the larger axis of the estimate's horizontal position covariance in the
// local ENU, clamped to [prior_sigma_min_m, prior_sigma_max_m]; frames
// before the flight software has a valid estimate publish an invalid fix.
// `prior: truth_error`: the true camera pose with a horizontal error drawn
// N(0, prior_sigma_m) per axis (and a vertical one of a quarter of that)
// each frame, from the model's random stream (the registration's accuracy
// from a known prior error, independent of any navigation).
//
// `prior_check`: `report` (the default with prior: navigation) publishes a
// fix that lies beyond prior_sigma_count sigma of the prior (status
// outside_prior), for the filter to gate against its own covariance and, when
// consecutive ones agree before any fix was accepted, to reset to
// (nav/reacquire.h): a prior from an overconfident estimate must not refuse
// the true match; `reject` (the default with prior: truth_error, whose sigma
// is the drawn error's own) refuses it as the registration's outlier.
//
// Maps: built at the first frame from the run's terrain (trn/map_database.h),
// each map's sun = the descent's sun + map_sun_offset_deg; or read from and
// written to map_cache (a folder; one MAPDIR per map, reused when its
// map.json matches). Each frame uses the map with the GSD closest to the
// image's GSD at nadir among the maps that cover the nadir point.
//
// Scenario block (under `sensors:`):
// clang-format off
//   trn:
//     type: trn
//     camera: ../sensors/trn_camera.yaml  # camera YAML (sensors/camera.h)
//     rate_hz: 0.2
//     phases: [braking, approach]         # default
//     max_height_m: 8000
//     min_height_m: 500
//     sun_azimuth_deg: 90                 # the descent's sun at the site
//     sun_elevation_deg: 20
//     map_sun_offset_deg: [20, 5]         # azimuth, elevation added for the maps
//     method: auto                        # orb | akaze | sift | ncc | auto
//     prior: navigation                   # navigation | truth_error
//     prior_sigma_m: 100                  # truth_error: the drawn error's 1-sigma
//     prior_sigma_min_m: 100              # navigation: the clamp on the sigma
//     prior_sigma_max_m: 1000
//     prior_check: report                 # report | reject (see above)
//     maps:                               # centre east/north in L, size, GSD
//       - {center_m: [-20000, 0], size_m: [44000, 10000], gsd_m: 12}
//       - {center_m: [-6000, 0], size_m: [14000, 6000], gsd_m: 6}
//     map_cache: maps                     # optional, relative to the scenario
// clang-format on

#include "sim/scheduler.h"

namespace trnsim {

/// Registers the "trn" model type.
void RegisterTrnModel(ScheduledModelRegistry* registry);

}  // namespace trnsim

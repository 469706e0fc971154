# Closed-loop LSAM descent with terrain-relative navigation on the
# sliding-window smoother (nav/smoother.h): closed_loop_lsam_trn.yaml with
# `nav.estimator: smoother`, the EKF beside it as the baseline on the same
# measurements (nav/baseline_estimate.csv, summary.json nav.baseline). The
# TRN prior is the flying smoother's estimate and covariance.
# Run: trnsim run data/scenarios/closed_loop_lsam_trn_smoother.yaml --out run-closed-loop-trn-smoother
name: closed_loop_lsam_trn_smoother
seed: 1
nav:
  mode: filter
  estimator: smoother
  smoother: {keyframe_rate_hz: 2, window_keyframes: 20}
  baseline: ekf                   # the EKF beside it on the same measurements
  initial_knowledge: {along_track_m: 300, cross_track_m: 100, radial_m: 50, velocity_mps: 0.1}
vehicle: ../vehicles/lsam.yaml
site: {lat_deg: 0.0, lon_deg: 23.5}
gravity: {model: builtin}
terrain:
  base: ellipsoid
  layers:
    - procedural:                # the track from 8 km height (33 km uprange) to the site
        site_lat_deg: 0.0
        site_lon_deg: 22.923265    # 17.5 km west of the site
        size_m: [46000, 10000]
        resolution_m: 6
        seed: 20261212
        craters: {d_max_m: 2000}
        rocks: {k: 0.0}
        roughness: {rms_m: 2.0, reference_scale_m: 2000}
      interpolation: bicubic
    - detail:                    # nominal_lsam_trn's detail below the 6 m posts
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.1
        seed: 20261219
        craters: {d_max_m: 24}
        rocks: {k: 0.02, d_max_m: 2.0}
        roughness: {rms_m: 0.024, reference_scale_m: 7.8, hurst: 0.8}
        cache_mb: 512
# The flight software's map: the terrain at 12 m posts (the detail finer than
# them left out), as an orbital DEM holds it.
onboard_map: {spacing_m: 12}
orbit: {altitude_m: 100000, initial_phase_deg: 240}
deorbit: {burn: impulsive, delta_v_mps: 18}
pdi: {altitude_m: 19300}
guidance:
  rate_hz: 10
  approach: {gate_height_m: 1200, gate_range_m: 2000, duration_s: 60, azimuth_deg: 90}
  vertical_descent: {start_height_m: 97, deceleration_mps2: 0.1, touchdown_speed_mps: 0.8}
targeting:
  periapsis_altitude_m: 19000
  ignition_throttle: 0.95
  peak_throttle: 0.99
sensors:
  altimeter: {rate_hz: 5}
  velocimeter: {rate_hz: 5}
  imu:
    sensor: ../sensors/imu.yaml
  trn:
    type: trn
    camera: ../sensors/trn_camera.yaml
    rate_hz: 0.2
    phases: [braking, approach]
    max_height_m: 8000
    min_height_m: 500
    sun_azimuth_deg: 90
    sun_elevation_deg: 20
    map_sun_offset_deg: [20, 5]   # the maps' sun: azimuth 110 deg, elevation 25 deg
    method: auto
    prior: navigation             # the filter's estimate and covariance
    prior_sigma_min_m: 100        # the search never narrower than the 100 m of nominal_lsam_trn
    prior_sigma_max_m: 1000
    maps:
      - {center_m: [-19000, 0], size_m: [40000, 9600], gsd_m: 12}
      - {center_m: [-5000, 0], size_m: [14000, 6000], gsd_m: 6}
output: {rate_hz: 1, terrain_map_half_width_m: 5000, terrain_map_points: 97}
reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}

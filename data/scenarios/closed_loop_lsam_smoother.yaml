# Closed-loop LSAM descent on the sliding-window smoother (nav/smoother.h):
# closed_loop_lsam.yaml with `nav.estimator: smoother`, 2 keyframes a second
# in a 20-keyframe (10 s) window, solved with Ceres at each keyframe; the
# same sensors, models and initial knowledge as the EKF run.
# Run: trnsim run data/scenarios/closed_loop_lsam_smoother.yaml --out run-closed-loop-smoother
name: closed_loop_lsam_smoother
seed: 1
nav:
  mode: filter
  estimator: smoother
  smoother: {keyframe_rate_hz: 2, window_keyframes: 20}
  initial_knowledge: {along_track_m: 300, cross_track_m: 100, radial_m: 50, velocity_mps: 0.1}
vehicle: ../vehicles/lsam.yaml
site: {lat_deg: 0.0, lon_deg: 23.5}
gravity: {model: builtin}
# The world of data/terrain/world_nominal.yaml: the 24 km procedural layer at
# 30 m posts and procedural detail (env/world_detail.h) over the ground track
# from before PDI to 10 km past the site, +-20 km cross-range, down to 10 cm
# posts.
terrain:
  base: ellipsoid
  layers:
    - procedural:
        size_m: [24000, 24000]
        resolution_m: 30
        seed: 20261212
        roughness: {rms_m: 2.0, reference_scale_m: 2000}
      interpolation: bicubic
    - detail:
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.1
        seed: 20261216
        craters: {d_max_m: 120}
        rocks: {k: 0.02, d_max_m: 2.0}
        roughness: {rms_m: 0.15, reference_scale_m: 60, hurst: 0.8}
        cache_mb: 512
# The flight software's map: the world at 60 m posts (the detail finer than
# them left out), as an orbital DEM holds it.
onboard_map: {spacing_m: 60}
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
output: {rate_hz: 1, terrain_map_half_width_m: 12000, terrain_map_points: 97}
reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}

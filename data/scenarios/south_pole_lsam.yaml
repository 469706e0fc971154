# LSAM to a south-polar site (89.5 S, 45 E: the latitudes of the Artemis
# candidate regions) on LOLA's LDEM_4 with procedural detail at every scale
# (env/world_detail.h) along the ground track, under the Sun from the
# ephemeris at 2 deg of elevation (2027-11-09 22:00 UTC, near the highest it
# gets there): long shadows, the hard case for TRN and HDA. LP165P gravity.
# Needs ../shared/data/moon (LDEM_4, LP165P).
# Run: trnsim run data/scenarios/south_pole_lsam.yaml --out run-south-pole
name: south_pole_lsam
seed: 1
nav: {mode: perfect}
vehicle: ../vehicles/lsam.yaml
site: {lat_deg: -89.5, lon_deg: 45.0}
gravity: {model: ../../../shared/data/moon/LP165P.cof, degree: 165, targeting_degree: 8}
# The detail plane is the site's oblique stereographic projection, regular at
# the pole (which lies 15 km from the site, inside the detail's box).
# LDEM_4 bicubic: near the pole its 0.25 deg columns are 130 m wide and 7.6
# km long, and bilinear facets there show as bands at a sun 2 deg up.
terrain:
  base: {dem: ../../../shared/data/moon/LDEM_4.LBL, interpolation: bicubic}
  layers:
    - detail:
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.02
        seed: 20261217
        craters: {d_max_m: 2000}
        rocks: {k: 0.02, d_max_m: 2.0}
        roughness: {rms_m: 8.0, reference_scale_m: 2000, hurst: 0.8}
        cache_mb: 512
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
  hazard_lidar:
    type: flash_lidar
    sensor: ../sensors/flash_lidar.yaml
    rate_hz: 1
    phases: [approach]
    max_height_m: 1000
    max_frames: 60
    pointing: nadir
  nav_camera:
    type: camera
    camera: ../sensors/nav_camera.yaml
    rate_hz: 0.2
    phases: [braking, approach, vertical_descent]
    max_height_m: 8000
    sun_utc: "2027-11-09T22:00:00"
output: {rate_hz: 1, terrain_map_half_width_m: 15000, terrain_map_points: 61}
reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}

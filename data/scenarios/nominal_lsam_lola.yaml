# Nominal LSAM descent on real data: LP165P gravity (165x165) and the LOLA
# LDEM_4 global DEM (0.25 deg). The paths point at the repository's sibling
# ../shared/data/moon/ (relative to this file: ../../../shared/...); a clear
# error names the missing file when it is absent.
name: nominal_lsam_lola
seed: 1
nav: {mode: perfect}
vehicle: ../vehicles/lsam.yaml
site: {lat_deg: 0.0, lon_deg: 23.5}
gravity: {model: ../../../shared/data/moon/LP165P.cof, degree: 165, targeting_degree: 8}
# LDEM_4 (0.25 deg posts, 7.6 km at the equator) and procedural detail
# (env/world_detail.h) below its posts along the ground track, from before
# PDI to 10 km past the site, +-20 km cross-range, down to 10 cm posts:
# craters up to 2 km, fBm from 2 km, rocks, as south_pole_lsam's.
terrain:
  base: ../../../shared/data/moon/LDEM_4.LBL
  layers:
    - detail:
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.1
        seed: 20261218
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
output: {rate_hz: 1, terrain_map_half_width_m: 15000, terrain_map_points: 61}
# The numbers this run is compared with in summary.json (REFERENCE.md, the LSAM).
reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}

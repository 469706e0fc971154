# Nominal LSAM descent with hazard detection and avoidance in the loop: the
# target lies in a boulder field over the world of
# data/terrain/world_nominal.yaml: a 200 m square procedural layer at 0.1 m
# posts around the site adds Golombek-Rapp rocks (k = 0.08 over the world's
# 0.02) to the world's craters from 0.3 m, rocks and fBm. In the approach,
# below 600 m above the site, the hazard LIDAR
# (data/sensors/hazard_lidar.yaml) steps its gimbal over a 3 x 3 scan around
# the target, the flight software maps the hazards from the nine frames
# placed with its navigation estimate (sim/hda_model.h) and diverts to the
# selected site through the retargeting guidance. summary.json has an `hda`
# block (scored against the truth terrain) and
# touchdown.distance_to_selected_site_m; the maps are in hda/.
# Run: trnsim run data/scenarios/nominal_lsam_hda.yaml --out run-hda
name: nominal_lsam_hda
seed: 1
nav: {mode: perfect}
vehicle: ../vehicles/lsam.yaml
site: {lat_deg: 0.0, lon_deg: 23.5}
gravity: {model: builtin}
terrain:
  base: ellipsoid
  layers:
    - procedural:
        size_m: [24000, 24000]
        resolution_m: 30
        seed: 20261212
        roughness: {rms_m: 2.0, reference_scale_m: 2000}
      interpolation: bicubic
    - detail:                    # the world of data/terrain/world_nominal.yaml
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.1
        seed: 20261216
        craters: {d_max_m: 120}
        rocks: {k: 0.02, d_max_m: 2.0}
        roughness: {rms_m: 0.15, reference_scale_m: 60, hurst: 0.8}
        cache_mb: 512
    - procedural:                # the boulder field: rocks in excess of the world's
        size_m: [200, 200]
        resolution_m: 0.1
        seed: 7
        craters: {enabled: false}          # the world's craters (0.3-120 m) are there
        rocks: {k: 0.08, d_min_m: 0.2, d_max_m: 3.0}   # over the world's k = 0.02
        roughness: {enabled: false}
      blend_margin_m: 10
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
    sensor: ../sensors/hazard_lidar.yaml
    pointing: gimbal
    gimbal: {grid: [3, 3], spacing_m: 36}
    max_height_m: 600
    max_frames: 9
hda: {sensor: hazard_lidar, frames: 9, max_divert_m: 150}
output: {rate_hz: 1, terrain_map_half_width_m: 12000, terrain_map_points: 97}

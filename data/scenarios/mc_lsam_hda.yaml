# Monte Carlo of hazard detection and avoidance: the nominal_lsam_hda
# scenario (a boulder field around the target, the hazard LIDAR's 3 x 3
# gimbal scan in the approach, a divert to the selected site) with a new
# world and boulder field per run: the world's detail seed (its craters,
# rocks and fBm) and the 200 m layer's (its excess rocks) are drawn per run.
# mc_summary.json has an `hda` block: maps ok and failed, selected sites
# truly safe (scored against each run's truth terrain), pooled and per-run
# false-negative and false-positive rates.
# Run: trnsim mc data/scenarios/mc_lsam_hda.yaml --runs 200 --out mc-hda
name: mc_lsam_hda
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
dispersions:
  terrain.layers.1.detail.seed: {uniform: {min: 1, max: 1000000}}
  terrain.layers.2.procedural.seed: {uniform: {min: 1, max: 1000000}}

# Monte Carlo LSAM descent: the nominal_lsam scenario plus dispersions of the
# initial state (orbit), the vehicle (mass, thrust, Isp), the sensors'
# specifications, the terrain and the site. Run i draws every parameter from
# the RNG stream "dispersions/<key>" of (seed, i) (sim/dispersion.h).
# Run: trnsim mc data/scenarios/mc_lsam.yaml --runs 8 --out mc-lsam
name: mc_lsam
seed: 1
nav: {mode: perfect}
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
output: {rate_hz: 1, terrain_map_half_width_m: 12000, terrain_map_points: 97}
dispersions:
  # initial state: the orbit (and so the navigation's knowledge of it)
  orbit.altitude_m: {normal: {mean: 100000, sigma: 200}}
  orbit.initial_phase_deg: {normal: {mean: 240, sigma: 0.05}}
  # vehicle (vehicle: is a file; its keys are read into the tree)
  vehicle.mass_kg: {normal: {mean: 42284, sigma: 100}}
  vehicle.main_engine.thrust_n: {normal: {mean: 66700, sigma: 300}}
  vehicle.main_engine.isp_s: {normal: {mean: 440, sigma: 1.0}}
  # sensor specifications
  sensors.altimeter.bias_sigma_m: {uniform: {min: 0.5, max: 2.0}}
  sensors.velocimeter.bias_sigma_mps: {uniform: {min: 0.01, max: 0.05}}
  # terrain and site
  terrain.layers.0.procedural.seed: {uniform: {min: 1, max: 1000000}}
  terrain.layers.1.detail.seed: {uniform: {min: 1, max: 1000000}}
  site.lon_deg: {uniform: {min: 23.45, max: 23.55}}

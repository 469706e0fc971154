# Resolved configuration of data/scenarios/nominal_lsam.yaml (every value, defaults included)
name: nominal_lsam
seed: 1
run_index: 0
nav: {mode: perfect}
onboard_map: {spacing_m: 0, bias_sigma_m: 0, noise_sigma_m: 0}
vehicle:
  'ame: LSAM
  moun_kg: 42284
  propellant_kg: 17399
  main_engine: {count: 4, thþÿÿÿrust_n: 66700, isp_s: 440, throttle_min: 0.10000000000000001, throttle_max: 1}
  rcs: {count: 16, thrust_n: 445, isp_s: 317}
site: {lat_deg: 0, lon_deg: 23.5}
gravity: {model: "builtin", degree: -1, targeting_degree: 8}
terrain:
  base: ellipsoid
  layers:
    - procedural:
        site_lat_deg: 0
        site_lon_deg: 23.5
        size_m: [24000, 24000]
        resolution_m: 30
        base_height_m: 0
        seed: 20261212
        craters: {enabled: true, sfd_k: 0.079432823472427999, sfd_exponent: 2, d_min_m: 0, d_max_m: 500, degradation: {model: uniform, tau_max: 0.050000000000000003, kappa_t_m2: 2500}, list: []}
        rocks: {enabled: true, k: 0.050000000000000003, d_min_m: 0, d_max_m: 4, height_ratio: 0.5, shape: hemispheroid}
        roughness: {enabled: true, hurst: 0.80000000000000004, rms_m: 2, reference_scale_m: 2000, min_wavelength_m: 0}
      mode: add
      blend_margin_m: 0
orbit: {altitude_m: 100000, initial_phase_deg: 240}
deorbit: {burn: impulsive, delta_v_mps: 18}
pdi: {altitude_m: 19300}
guidance:
  rate_hz: 10
  freeze_tgo_s: 4
  approach: {gate_height_m: 1200, gate_range_m: 2000, duration_s: 60, azimuth_deg: 45}
  vertical_descent: {start_height_m: 97, deceleration_mps2: 0.10000000000000001, touchdown_speed_mps: 0.80000000000000004, cutoff_height_m: -1, velocity_gain_per_s: 0.5, horizontal_bandwidth_radps: 0.40000000000000002, horizontal_damping: 1}
targeting:
  periapsis_altitude_m: 19000
  solve_delta_v: true
  ignition_throttle: 0.94999999999999996
  peak_throttle: 0.98999999999999999
  max_braking_throttle: 1
!  max_iterations: 40
  periapsis_tolerance_m: 5
  throttle_tolerance: 0.00050000000000000001
  max_gate_position_error_m: 25
  max_gate_velocity_error_mps: 1
  optimize_propellant: false
  optimize_max_throttle: 1
  optimize_min_ignition_throttle: 0.40000000000000002
  optimize_iterations: 12
  scan_start_fraction: 0.69999999999999996
  scan_groutput: {rate_hz: 1, terrain_map_half_width_m: 12000, terrain_map_points: 97}
limits: {max_flight_time_s: 30000, max_touchdown_vertical_speed_mps: 3, max_touchdown_horizowth: 1.0800000000000001
sensors:
  altimeter: {rate_hz: 5}
  velocimeter: {rate_hz: 5}
output: {rate_hz: 1, terrain_map_half_width_m: 12000, terrain_map_points: 97}
limits: {max_flight_time_s: 30000, max_touchdown_vertical_speed_mps: 3, max_touchdown_horizontal_speed_mps: 1.5}
reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}

# Nominal LSAM descent with terrain-relative navigation: the nominal_lsam
# scenario over a procedural terrain that covers the track from 8 km height
# (33 km uprange) down to the site at 6 m posts, with procedural detail
# (env/world_detail.h) below them along the whole track (craters under 24 m,
# rocks, fBm from 7.8 m, to 10 cm posts), and a TRN model that renders
# a 60 deg nadir frame every 5 s from 8 km down to 500 m, registers it against
# map databases built by the run (12 and 6 m/px, their sun 20 deg away in
# azimuth and 5 deg higher than the descent's) and logs each fix with its
# truth in sensors/trn.csv.
# Run: trnsim run data/scenarios/nominal_lsam_trn.yaml --out run-lsam-trn
name: nominal_lsam_trn
seed: 1
nav: {mode: perfect}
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
    - detail:
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.1
        seed: 20261219
        craters: {d_max_m: 24}
        rocks: {k: 0.02, d_max_m: 2.0}
        roughness: {rms_m: 0.024, reference_scale_m: 7.8, hurst: 0.8}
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
  trn:                          # fixes into sensors/trn.csv, TrnFixMeasurement on the bus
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
    prior: truth_error            # perfect navigation: a drawn 100 m prior error, not truth
    prior_sigma_m: 100
    maps:
      - {center_m: [-19000, 0], size_m: [40000, 9600], gsd_m: 12}
      - {center_m: [-5000, 0], size_m: [14000, 6000], gsd_m: 6}
output: {rate_hz: 1, terrain_map_half_width_m: 5000, terrain_map_points: 97}
# The numbers this run is compared with in summary.json (REFERENCE.md, the LSAM).
reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}

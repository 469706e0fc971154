# The nominal descent's world (data/scenarios/nominal_lsam_sensors.yaml's
# site, approach from the west): the bare ellipsoid, the scenario's 24 km
# procedural layer at 30 m posts (craters from 120 m, fBm down to 60 m), and
# procedural detail over the ground track from before PDI to 10 km past the
# site, +-20 km cross-range, down to 10 cm posts, continuing both spectra
# below the layer's (env/world_detail.h): craters up to 120 m, fBm from 60 m.
#   trnsim terrain generate data/terrain/world_nominal.yaml --center 0,23.5 \
#     --size-m 200,200 --spacing-m 0.5 --out site.tif
terrain:
  site: {lat_deg: 0.0, lon_deg: 23.5}
  base: ellipsoid
  layers:
    - procedural:
        size_m: [24000, 24000]
        resolution_m: 30
        seed: 20261212
        roughness: {rms_m: 2.0, reference_scale_m: 2000}
      interpolation: bicubic   # C1 between the 30 m posts: no faceted shading under the detail
    - detail:
        center_m: [-250000, 0]
        size_m: [520000, 40000]
        finest_m: 0.1
        seed: 20261216
        craters: {d_max_m: 120}
        rocks: {k: 0.02, d_max_m: 2.0}
        roughness: {rms_m: 0.15, reference_scale_m: 60, hurst: 0.8}
        cache_mb: 512

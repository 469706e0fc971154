# Procedural terrain: a 2 km x 2 km region at 1 m around an equatorial site.
#   trnsim terrain generate data/terrain/procedural_site.yaml --out site.tif
# Heights are above the simulation ellipsoid (a = 1738.54 km, b = 1738.00 km).
# The model and every key are described in README.md ("## Terrain") and env/procedural.h.
site_lat_deg: 0.0
site_lon_deg: 0.0
size_m: [2000.0, 2000.0]    # east, north
resolution_m: 1.0
base_height_m: 0.0
seed: 20261212
craters:
  sfd_k: 0.0794328          # Trask equilibrium: N(>D) = 10^-1.1 D^-2 per m^2
  sfd_exponent: 2.0
  d_min_m: 4.0              # 4 grid cells
  d_max_m: 400.0
  degradation:
    model: uniform          # none | uniform | age
    tau_max: 0.05           # diffusion age kappa t / R^2 (0.05 leaves ~half the depth)
  list:                     # a known fresh crater 300 m east of the site
    - {x_m: 300.0, y_m: 0.0, diameter_m: 120.0, tau: 0.0}
rocks:
  k: 0.05                   # Golombek-Rapp fractional area (moderately rocky)
  d_min_m: 2.0              # 2 grid cells
  d_max_m: 6.0
  height_ratio: 0.5
  shape: hemispheroid
roughness:
  hurst: 0.8
  rms_m: 0.3
  reference_scale_m: 100.0
  min_wavelength_m: 2.0

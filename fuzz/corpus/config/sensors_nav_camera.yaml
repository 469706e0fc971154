# Navigation camera (nadir-looking when mounted with the default mounting on a
# body whose +z points down the thrust axis; see README "Camera rendering").
# Every key is optional; unknown keys are errors.
name: nav_camera
rate_hz: 1.0
width: 512
height: 512
fov_deg: 30.0            # horizontal; or give fx, fy, cx, cy (pixels) instead
distortion: {k1: -0.02, k2: 0.0, k3: 0.0, p1: 0.0, p2: 0.0}   # Brown-Conrady
bits: 12                 # 8 -> PNG, 12/16 -> 16-bit TIFF
exposure:
  time_s: 0.004
  signal_e_per_s_at_unit_if: 1.6667e7   # full well at I/F = 0.3
  full_well_e: 20000
  read_noise_e: 8
  dark_current_e_per_s: 20
  black_level_dn: 16
psf_sigma_px: 0.5        # Gaussian point-spread function
noise: true
near_m: 0.5
shadows: true
renderer: auto           # egl (headless OpenGL), raycast (Embree, CPU) or auto (raycast
                         # when EGL is a software renderer such as llvmpipe, else egl)
raycast:
  samples_per_pixel: 1   # 1, 4, 9 or 16 rays per pixel (k x k sub-pixel grid)
  threads: 0             # 0 = all cores
photometry:
  model: lunar_lambert   # lambert, lommel_seeliger, lunar_lambert (McEwen L(g)), hapke
  albedo: 0.12           # normal albedo (I/F at i = 30, e = 0, g = 30 deg)
  ambient: 0.002         # earthshine, fraction of the albedo
  hapke: {w: 0.25, b0: 1.0, h: 0.06, b: -0.3}
mesh:
  half_width_m: 5000     # mesh extent around the site (landing frame)
  finest_spacing_m: 0    # 0 = the terrain's native post spacing
  tile_quads: 64
  detail_radius_m: 0     # > 0: coarser finest levels beyond this distance from the site
gl:
  platform: auto         # auto (device, then surfaceless), device, surfaceless
  shadow_map_size: 2048
  lod_pixels: 1.5
gpu_memory_budget_mb: 1024
mounting:
  position_m: [0.0, 0.0, 0.0]
  rpy_deg: [0.0, 0.0, 0.0]

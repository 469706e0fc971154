# TRN camera: a wide nadir camera (the Mars 2020 LVS camera had a 90 deg
# field of view) so that a 6 m/px map still holds enough of the view at
# 500 m. Every key is optional; unknown keys are errors (sensors/camera.h).
name: trn_camera
rate_hz: 0.2
width: 512
height: 512
fov_deg: 60.0
distortion: {k1: 0.0, k2: 0.0, k3: 0.0, p1: 0.0, p2: 0.0}
bits: 12
psf_sigma_px: 0.5
noise: true
shadows: true
renderer: raycast
raycast: {samples_per_pixel: 1, threads: 0}
photometry: {model: lunar_lambert, albedo: 0.12, ambient: 0.002}

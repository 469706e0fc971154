# Flash LIDAR for hazard detection (sensors/flash_lidar.h documents
# every key). Sensor frame S: boresight +z, image x = columns, y = rows.
# Mounting on the body B: trnsim's descent attitude has +z_B along the thrust
# (sim/flight.cpp), so roll 180 deg points the boresight along -z_B, below the
# vehicle, with the image x axis along +x_B (the horizontal velocity).
name: flash_lidar
resolution: [128, 128]        # [cols, rows]
fov_deg: [20, 20]             # [x, y], full angles
rate_hz: 30
min_range_m: 1
max_range_m: 1000
range_noise_sigma_m: 0.02     # 1-sigma, per pixel (HDL-class: ~1 cm)
range_resolution_m: 0         # quantization step (0: none)
beam_divergence_mrad: 2.7     # full angle: about one pixel (20 deg / 128)
subrays: 4                    # per pixel, averaged over the footprint
min_return_fraction: 0.5
dropout_probability: 0.001
scan: flash                   # flash | raster
readout_time_s: 0             # flash: 0 = global shutter, > 0 rolling rows
mounting:
  position_m: [0, 0, -1.0]
  rpy_deg: [180, 0, 0]
write_ply: true

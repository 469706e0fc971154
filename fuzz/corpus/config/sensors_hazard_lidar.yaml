# Hazard-detection flash LIDAR (sensors/flash_lidar.h documents every key): a
# narrow field on a gimbal (sensors/lidar_gimbal.h), after ALHAT's hazard
# detection system. 512 x 512 pixels over 2.2 deg: an instantaneous field of
# 0.075 mrad, 0.075 m per pixel across the line of sight at 1 km and at most
# 0.1 m along it out to 1.03 km at 39 deg incidence; one frame covers 38 m at
# 1 km, a 3 x 3 gimbal scan at 36 m steps about 110 m x 110 m. Scenario block:
#   hazard_lidar: {type: flash_lidar, sensor: ../sensors/hazard_lidar.yaml,
#                  pointing: gimbal, gimbal: {grid: [3, 3], spacing_m: 36}, ...}
name: hazard_lidar
resolution: [512, 512]        # [cols, rows]
fov_deg: [2.2, 2.2]           # [x, y], full angles
rate_hz: 30
min_range_m: 1
max_range_m: 2500
range_noise_sigma_m: 0.02     # 1-sigma, per pixel (HDL-class: ~1-2 cm)
range_resolution_m: 0
beam_divergence_mrad: 0.075   # full angle: one pixel
subrays: 1
min_return_fraction: 0.5
dropout_probability: 0.001
scan: flash
readout_time_s: 0
mounting:
  position_m: [0, 0, -1.0]
  rpy_deg: [180, 0, 0]
write_ply: false

# Multi-beam laser altimeter (sensors/laser_altimeter.h): beam
# count and directions in the sensor frame S (boresight +z).
name: laser_altimeter
rate_hz: 10
min_range_m: 1
max_range_m: 20000
range_noise_sigma_m: 0.1
range_noise_fraction: 1.0e-4
range_bias_sigma_m: 0.1
dropout_probability: 0.0
beams:
  - {azimuth_deg: 0, off_boresight_deg: 0}
  - {azimuth_deg: 0, off_boresight_deg: 15}
  - {azimuth_deg: 90, off_boresight_deg: 15}
  - {azimuth_deg: 180, off_boresight_deg: 15}
  - {azimuth_deg: 270, off_boresight_deg: 15}
mounting:
  position_m: [-0.5, 0, -1.0]
  rpy_deg: [180, 0, 0]

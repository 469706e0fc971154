# Navigation Doppler Lidar (sensors/doppler_lidar.h): three beams
# 22.5 deg off the boresight, 120 deg apart, range and line-of-sight velocity
# per beam, velocity vector by least squares.
name: ndl
rate_hz: 20
min_range_m: 0.5
max_range_m: 7000
max_speed_mps: 200
range_noise_sigma_m: 0.3
range_bias_sigma_m: 0.1
velocity_noise_sigma_mps: 0.01
velocity_bias_sigma_mps: 0.005
dropout_probability: 0.0
beams:
  - {azimuth_deg: 0, off_boresight_deg: 22.5}
  - {azimuth_deg: 120, off_boresight_deg: 22.5}
  - {azimuth_deg: 240, off_boresight_deg: 22.5}
mounting:
  position_m: [0.5, 0, -1.0]
  rpy_deg: [180, 0, 0]        # boresight along -z_B (down when the thrust is up)

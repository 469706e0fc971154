# Inertial measurement unit (sensors/imu.h): accelerometer (specific force in
# B) and gyro (angular rate of B relative to the inertial frame, in B) with
# turn-on bias, scale factor, misalignment, white noise and bias random walk.
# Every sigma is 1-sigma, per axis. Navigation-grade, LN-200-class datasheet
# values (REFERENCE.md, "For the navigation filter, TRN and HDA") unless marked
# "assumed". 1 ug = 9.80665e-6 m/s^2.
name: imu                             # sensor name
rate_hz: 100                          # sample rate [Hz], in (0, 10000]

accel_bias_ug: 300                    # turn-on bias, drawn per run [ug] (REFERENCE.md)
accel_bias_rw_ug_per_rts: 1.0         # bias random walk [ug/sqrt(s)] (assumed: ~24 ug after 600 s)
accel_vrw_ug_per_rthz: 50             # velocity random walk, white-noise density [ug/sqrt(Hz)] (REFERENCE.md)
accel_scale_ppm: 300                  # scale factor, drawn per run and axis [ppm] (REFERENCE.md)
accel_misalignment_arcsec: 20         # non-orthogonality, each off-diagonal term [arcsec] (assumed, ~0.1 mrad)
accel_dv_lsb_mps: 0                   # delta-velocity quantisation LSB [m/s]; 0 = off

gyro_bias_deg_per_h: 1.0              # turn-on bias, drawn per run [deg/h] (REFERENCE.md)
gyro_bias_rw_deg_per_h_per_rts: 0.005 # bias random walk [deg/h/sqrt(s)] (assumed: ~0.12 deg/h after 600 s)
gyro_arw_deg_per_rth: 0.07            # angle random walk, white-noise density [deg/sqrt(h)] (REFERENCE.md)
gyro_scale_ppm: 300                   # scale factor, drawn per run and axis [ppm] (REFERENCE.md)
gyro_misalignment_arcsec: 20          # non-orthogonality, each off-diagonal term [arcsec] (assumed, ~0.1 mrad)
gyro_dtheta_lsb_rad: 0                # delta-angle quantisation LSB [rad]; 0 = off

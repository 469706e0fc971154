# tests for sensors/.
# --- altimeter, velocimeter, sensor logs ---
trnsim_add_test(altimeter SOURCES altimeter_test.cpp LIBS trnsim::sensors)
trnsim_add_test(velocimeter SOURCES velocimeter_test.cpp LIBS trnsim::sensors)
trnsim_add_test(sensor_log SOURCES sensor_log_test.cpp LIBS trnsim::sensors)
# --- laser altimeter, flash LIDAR ---
trnsim_add_test(lidar_sensors
  SOURCES flash_lidar_test.cpp lidar_io_test.cpp lidar_beams_test.cpp
  LIBS trnsim::sensors)
# --- camera ---
trnsim_add_test(camera SOURCES camera_test.cpp LIBS trnsim::sensors nlohmann_json::nlohmann_json)
# --- inertial measurement unit ---
trnsim_add_test(imu SOURCES imu_test.cpp LIBS trnsim::sensors)
# --- EGL as a configure-time option (ray-cast camera without EGL) ---
trnsim_add_test(egl_option SOURCES egl_option_test.cpp LIBS trnsim::sensors trnsim::render)
target_compile_definitions(test_egl_option PRIVATE TRNSIM_EXPECT_EGL=$<BOOL:${TRNSIM_HAS_EGL}>)
# --- gimbal scan of the hazard LIDAR ---
trnsim_add_test(lidar_gimbal SOURCES lidar_gimbal_test.cpp LIBS trnsim::sensors)

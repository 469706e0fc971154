# sensors module.
# --- altimeter, velocimeter and their CSV logs ---
set(TRNSIM_SENSORS_DESCENT_SOURCES
  altimeter.cpp
  velocimeter.cpp
  sensor_log.cpp
)
# --- laser altimeter, flash LIDAR ---
set(TRNSIM_SENSORS_LIDAR_SOURCES
  lidar_common.cpp
  flash_lidar.cpp
  laser_altimeter.cpp
  doppler_lidar.cpp
  lidar_io.cpp
  point_cloud_io.cpp
)
# --- camera ---
set(TRNSIM_SENSORS_CAMERA_SOURCES
  camera.cpp
)
# --- inertial measurement unit ---
set(TRNSIM_SENSORS_IMU_SOURCES
  imu.cpp
)
trnsim_add_library(sensors
  ${TRNSIM_SENSORS_DESCENT_SOURCES}
  ${TRNSIM_SENSORS_LIDAR_SOURCES}
  ${TRNSIM_SENSORS_CAMERA_SOURCES}
  ${TRNSIM_SENSORS_IMU_SOURCES}
)
target_link_libraries(trnsim_sensors PUBLIC trnsim::render trnsim::env trnsim::core)
# --- camera: JSON sidecars ---
target_link_libraries(trnsim_sensors PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
# --- laser altimeter, flash LIDAR: GDAL (TIFF/PNG) and JSON stay private ---
target_link_libraries(trnsim_sensors PRIVATE GDAL::GDAL nlohmann_json::nlohmann_json)
# --- gimbal scan of a narrow-field flash LIDAR ---
target_sources(trnsim_sensors PRIVATE lidar_gimbal.cpp)

# sim: vehicle, dynamics and integrator, scheduler and phase sequencer,
# targeter, scenario runner and recorder.
trnsim_add_library(sim
  flight.cpp
  flight_software.cpp
  imu_model.cpp
  integrator.cpp
  run.cpp
  scenario.cpp
  scheduler.cpp
  sensor_models.cpp
  targeter.cpp
  vehicle.cpp
)
target_link_libraries(trnsim_sim
  PUBLIC trnsim::guidance trnsim::nav trnsim::sensors trnsim::render trnsim::env trnsim::core
  PRIVATE nlohmann_json::nlohmann_json)
# --- camera (camera area): the camera as a scheduled model ---
target_sources(trnsim_sim PRIVATE camera_model.cpp)
# --- lidar (lidar area): flash LIDAR, NDL and laser altimeter as scheduled models ---
target_sources(trnsim_sim PRIVATE lidar_models.cpp)

add_executable(trnsim
  main.cpp
  cmd_gravity.cpp
  cmd_terrain.cpp
  cmd_run.cpp
  cmd_report.cpp
  cmd_lidar.cpp
  cmd_render.cpp
)
target_include_directories(trnsim PRIVATE ${TRNSIM_SOURCE_ROOT})
target_link_libraries(trnsim PRIVATE trnsim::core trnsim::env CLI11::CLI11 nlohmann_json::nlohmann_json)
trnsim_target_options(trnsim)

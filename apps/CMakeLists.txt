add_executable(trnsim
  main.cpp
  cli.cpp
  cli_util.cpp
  cmd_gravity.cpp
  csv_readers.cpp
  cmd_terrain.cpp
  cmd_run.cpp
  cmd_report.cpp
  cmd_lidar.cpp
  cmd_render.cpp
  cmd_mc.cpp
)
target_include_directories(trnsim PRIVATE ${TRNSIM_SOURCE_ROOT})
target_link_libraries(trnsim PRIVATE trnsim::core trnsim::env CLI11::CLI11 nlohmann_json::nlohmann_json)
trnsim_target_options(trnsim)

# --- report: plots by an embedded matplotlib script ---
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/report_plots.py TRNSIM_REPORT_SCRIPT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS report_plots.py)
configure_file(report_script.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/apps/report_script.h @ONLY)
target_sources(trnsim PRIVATE report.cpp)
target_include_directories(trnsim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(trnsim PRIVATE TRNSIM_PLOT_PYTHON="${TRNSIM_PLOT_PYTHON}")
target_link_libraries(trnsim PRIVATE trnsim::sensors trnsim::render)

# --- run: trnsim run links the simulator ---
target_link_libraries(trnsim PRIVATE trnsim::sim)

# --- render: trnsim render links the camera, renderer and simulator ---
target_link_libraries(trnsim PRIVATE trnsim::sensors trnsim::render trnsim::sim fmt::fmt)

# --- montecarlo: trnsim mc, its plots by an embedded matplotlib script ---
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/mc_plots.py TRNSIM_MC_SCRIPT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS mc_plots.py)
configure_file(mc_script.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/apps/mc_script.h @ONLY)
target_link_libraries(trnsim PRIVATE trnsim::montecarlo)

# --- trn: trnsim trn register|map|fix ---
target_sources(trnsim PRIVATE cmd_trn.cpp)
target_link_libraries(trnsim PRIVATE trnsim::trn)
# --- hda: trnsim hda (hazard maps from flash-LIDAR frames) ---
target_sources(trnsim PRIVATE cmd_hda.cpp hda_frame_json.cpp)
target_link_libraries(trnsim PRIVATE trnsim::hda)
set_source_files_properties(cmd_hda.cpp cli_util.cpp PROPERTIES
  COMPILE_DEFINITIONS TRNSIM_DATA_DIR="${TRNSIM_SOURCE_ROOT}/data")

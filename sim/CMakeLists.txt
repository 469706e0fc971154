# sim: vehicle, dynamics and integrator, scheduler and phase sequencer,
# targeter, scenario runner and recorder.
trnsim_add_library(sim
  dispersion.cpp
  faults.cpp
  flight.cpp
  flight_software.cpp
  frame_terrain.cpp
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
# --- camera: the camera as a scheduled model ---
target_sources(trnsim_sim PRIVATE camera_model.cpp)
# --- lidar: flash LIDAR, NDL and laser altimeter as scheduled models ---
target_sources(trnsim_sim PRIVATE lidar_models.cpp)
# --- hda: the files of a hazard map ---
target_sources(trnsim_sim PRIVATE hda_products.cpp hda_model.cpp)
target_link_libraries(trnsim_sim PUBLIC trnsim::hda)
# --- montecarlo: campaigns (threads, shards, MPI ranks), their statistics ---
find_package(Threads REQUIRED)
trnsim_add_library(montecarlo
  montecarlo/campaign.cpp
  montecarlo/mpi.cpp
  montecarlo/statistics.cpp
)
target_link_libraries(trnsim_montecarlo
  PUBLIC trnsim::sim trnsim::core
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
# MPI is optional: without it `trnsim mc` runs threads and shards only. Its
# headers are seen by montecarlo/mpi.cpp alone.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  target_link_libraries(trnsim_montecarlo PRIVATE MPI::MPI_C)
  set_source_files_properties(montecarlo/mpi.cpp PROPERTIES COMPILE_DEFINITIONS TRNSIM_HAVE_MPI=1)
  message(STATUS "trnsim: MPI found (${MPI_C_LIBRARIES}); trnsim mc runs under mpirun")
else()
  message(STATUS "trnsim: MPI not found; trnsim mc runs without MPI")
endif()
# --- trn: terrain-relative navigation fixes as a scheduled model ---
target_sources(trnsim_sim PRIVATE trn_model.cpp)
target_link_libraries(trnsim_sim PUBLIC trnsim::trn)

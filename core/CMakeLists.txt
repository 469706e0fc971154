trnsim_add_library(core
  config.cpp
  errors.cpp
  frames.cpp
  log.cpp
  memory.cpp
  output.cpp
  rng.cpp
  threads.cpp
)
target_link_libraries(trnsim_core
  PUBLIC Eigen3::Eigen spdlog::spdlog fmt::fmt
  PRIVATE yaml-cpp)

# hda: hazard detection and avoidance from flash-LIDAR point clouds. PCL is
# seen by point_filter.cpp alone (without its io component, which needs VTK).
find_package(PCL 1.13 REQUIRED COMPONENTS common filters kdtree search)
trnsim_add_library(hda
  hda_config.cpp
  hazard_map.cpp
  point_filter.cpp
)
target_link_libraries(trnsim_hda PUBLIC trnsim::env trnsim::core PRIVATE fmt::fmt ${PCL_LIBRARIES})
target_include_directories(trnsim_hda SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

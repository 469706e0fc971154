# trn: terrain-relative navigation (map database, image-to-map registration,
# position fixes). OpenCV stays private to this module.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
trnsim_add_library(trn
  registration.cpp
  map_database.cpp
  position_fix.cpp
)
target_link_libraries(trnsim_trn PUBLIC trnsim::render trnsim::env trnsim::core
  PRIVATE ${OpenCV_LIBS} fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(trnsim_trn SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

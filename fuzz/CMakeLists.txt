# libFuzzer targets of the readers (TRNSIM_BUILD_FUZZ=ON, preset `fuzz`; clang
# only). The tree compiles just the reader code the targets need, once, into
# one static library with -fsanitize=fuzzer-no-link,address,undefined
# (render/gl_renderer.cpp without EGL: its config strings only; no Embree).
# The configuration loaders share their .cpp files with the models they
# configure, so the closure of those objects is built too (the integrator, the
# flight software, the navigation filter, the ray-cast renderer), and
# --gc-sections drops what no target reaches. Each target runs under CTest
# label `fuzz` for TRNSIM_FUZZ_SECONDS (20) on its seed corpus
# (fuzz/corpus/NAME, files made by the project's own writers, plus the
# regression inputs of crashes found), from the fixed libFuzzer seed
# TRNSIM_FUZZ_SEED (1), so that a CI run repeats the inputs of the runs
# before it (a longer run with -seed=0 draws a new sequence). The TRN
# readers bring OpenCV (Debian's, uninstrumented) into the tree.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TRNSIM_BUILD_FUZZ needs clang (cmake --preset fuzz uses clang-14)")
endif()
set(TRNSIM_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest -L fuzz")
set(TRNSIM_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed of the ctest runs (0: a new one each run)")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(GDAL CONFIG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)

get_filename_component(TRNSIM_FUZZ_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
set(TRNSIM_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -O1 -gline-tables-only -ffunction-sections -fdata-sections)

# The readers and the configuration loaders, and what their objects call.
set(TRNSIM_FUZZ_SOURCES
  core/config.cpp core/errors.cpp core/frames.cpp core/log.cpp core/memory.cpp core/output.cpp
  core/rng.cpp core/threads.cpp
  env/moon.cpp env/gravity_field.cpp env/gravity_builtin.cpp env/gravity_sh.cpp
  env/geo_raster.cpp env/terrain.cpp env/dem.cpp env/procedural.cpp env/terrain_stack.cpp
  env/world_detail.cpp
  sensors/point_cloud_io.cpp sensors/lidar_common.cpp sensors/altimeter.cpp
  sensors/velocimeter.cpp sensors/imu.cpp sensors/laser_altimeter.cpp sensors/flash_lidar.cpp
  sensors/doppler_lidar.cpp sensors/camera.cpp
  render/photometry.cpp render/gl_renderer.cpp render/scene_renderer.cpp render/image_io.cpp
  render/raycast_renderer.cpp render/terrain_mesh.cpp
  guidance/descent_guidance.cpp guidance/phase.cpp
  nav/nav_source.cpp nav/nav_filter.cpp
  hda/hda_config.cpp
  sim/scenario.cpp sim/vehicle.cpp sim/targeter.cpp sim/dispersion.cpp sim/flight.cpp
  sim/flight_software.cpp sim/integrator.cpp sim/scheduler.cpp sim/faults.cpp
  env/sun.cpp trn/map_database.cpp trn/position_fix.cpp trn/registration.cpp
  apps/csv_readers.cpp apps/hda_frame_json.cpp)
list(TRANSFORM TRNSIM_FUZZ_SOURCES PREPEND ${TRNSIM_FUZZ_ROOT}/)
add_library(trnsim_fuzz_readers STATIC ${TRNSIM_FUZZ_SOURCES})
target_include_directories(trnsim_fuzz_readers PUBLIC ${TRNSIM_FUZZ_ROOT})
target_compile_options(trnsim_fuzz_readers PUBLIC ${TRNSIM_FUZZ_FLAGS}
  PRIVATE -fsanitize=fuzzer-no-link)
target_include_directories(trnsim_fuzz_readers SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(trnsim_fuzz_readers PUBLIC Eigen3::Eigen spdlog::spdlog fmt::fmt yaml-cpp
  GDAL::GDAL nlohmann_json::nlohmann_json ${OpenCV_LIBS})

enable_testing()
# trnsim_add_fuzzer(NAME MAX_LEN N [MEMORY_MB M]): fuzz_NAME from
# NAME_fuzzer.cpp, seeds in corpus/NAME; TRNSIM_MEMORY_LIMIT_MB=M (256) for
# the run, so that a header asking for a huge raster meets trnsim's limit.
function(trnsim_add_fuzzer name)
  cmake_parse_arguments(F "" "MAX_LEN;MEMORY_MB" "" ${ARGN})
  if(NOT F_MEMORY_MB)
    set(F_MEMORY_MB 256)
  endif()
  add_executable(fuzz_${name} ${name}_fuzzer.cpp)
  target_link_libraries(fuzz_${name} PRIVATE trnsim_fuzz_readers)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined
    -Wl,--gc-sections)
  target_compile_definitions(fuzz_${name} PRIVATE TRNSIM_SOURCE_DIR="${TRNSIM_FUZZ_ROOT}")
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work/${name})
  file(MAKE_DIRECTORY ${work} ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  add_test(NAME fuzz.${name}
    COMMAND fuzz_${name} -max_total_time=${TRNSIM_FUZZ_SECONDS} -seed=${TRNSIM_FUZZ_SEED}
      -timeout=10 -rss_limit_mb=2048
      -max_len=${F_MAX_LEN} -print_final_stats=1
      -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name}-
      ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz
    TIMEOUT 600 ENVIRONMENT "TRNSIM_MEMORY_LIMIT_MB=${F_MEMORY_MB};TMPDIR=${CMAKE_CURRENT_BINARY_DIR}")
endfunction()

trnsim_add_fuzzer(config MAX_LEN 16384)
trnsim_add_fuzzer(gravity_cof MAX_LEN 8192)
trnsim_add_fuzzer(gravity_tab MAX_LEN 8192)
trnsim_add_fuzzer(pcd MAX_LEN 4096)
trnsim_add_fuzzer(ply MAX_LEN 4096)
trnsim_add_fuzzer(points_csv MAX_LEN 4096)
trnsim_add_fuzzer(trajectory_csv MAX_LEN 8192)
# A DEM of 8 M posts (32 MiB) reads in about a second under the sanitizers.
trnsim_add_fuzzer(dem MAX_LEN 16384 MEMORY_MB 32)
trnsim_add_fuzzer(trn_map MAX_LEN 4096)
trnsim_add_fuzzer(trn_frame MAX_LEN 4096)
trnsim_add_fuzzer(hda_frame MAX_LEN 2048)
trnsim_add_fuzzer(image MAX_LEN 16384 MEMORY_MB 64)

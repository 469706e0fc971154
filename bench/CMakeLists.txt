# trnsim_add_bench(NAME SOURCES a.cpp ... LIBS trnsim::env ...): executable bench_NAME.
function(trnsim_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(bench_${name} ${B_SOURCES})
  target_include_directories(bench_${name} PRIVATE ${TRNSIM_SOURCE_ROOT})
  target_link_libraries(bench_${name} PRIVATE benchmark::benchmark ${B_LIBS})
  get_filename_component(shared_data ${TRNSIM_SOURCE_ROOT}/../shared/data ABSOLUTE)
  target_compile_definitions(bench_${name} PRIVATE TRNSIM_SHARED_DATA_DIR="${shared_data}"
                                                   TRNSIM_SOURCE_DIR="${TRNSIM_SOURCE_ROOT}")
  trnsim_target_options(bench_${name})
endfunction()
# --- gravity benchmarks ---
trnsim_add_bench(gravity SOURCES gravity_bench.cpp LIBS trnsim::env trnsim::core)
# --- terrain benchmarks ---
trnsim_add_bench(terrain SOURCES terrain_bench.cpp LIBS trnsim::env trnsim::core)
# --- descent benchmarks ---
trnsim_add_bench(descent SOURCES descent_bench.cpp LIBS trnsim::sim)
# --- sensors benchmarks ---
trnsim_add_bench(sensors SOURCES sensors_bench.cpp LIBS trnsim::sensors)
# --- lidar benchmarks ---
trnsim_add_bench(lidar SOURCES lidar_bench.cpp LIBS trnsim::sensors embree)
# --- camera benchmarks ---
trnsim_add_bench(camera SOURCES camera_bench.cpp LIBS trnsim::render embree)
# --- imu benchmarks ---
trnsim_add_bench(imu SOURCES imu_bench.cpp LIBS trnsim::sensors)
# --- nav benchmarks ---
trnsim_add_bench(nav SOURCES nav_bench.cpp LIBS trnsim::sim trnsim::nav)
# --- trn benchmarks ---
trnsim_add_bench(trn SOURCES trn_bench.cpp LIBS trnsim::trn)
# --- hda benchmarks ---
trnsim_add_bench(hda SOURCES hda_bench.cpp LIBS trnsim::hda trnsim::env)

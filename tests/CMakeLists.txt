include(GoogleTest)

# Real data lives beside the project (../shared/data); tests that need it skip
# with a message when it is absent.
get_filename_component(TRNSIM_SHARED_DATA_DIR ${TRNSIM_SOURCE_ROOT}/../shared/data ABSOLUTE)

add_library(trnsim_test_util STATIC test_util.cpp)
target_include_directories(trnsim_test_util PUBLIC ${TRNSIM_SOURCE_ROOT})
target_link_libraries(trnsim_test_util PUBLIC trnsim::core GTest::gtest GTest::gtest_main
  PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(trnsim_test_util PUBLIC
  TRNSIM_SHARED_DATA_DIR="${TRNSIM_SHARED_DATA_DIR}"
  TRNSIM_SOURCE_DIR="${TRNSIM_SOURCE_ROOT}")
# On the source, not the target: the target's definitions are those of the
# precompiled header below, which every test must share.
set_source_files_properties(test_util.cpp PROPERTIES
  COMPILE_DEFINITIONS TRNSIM_CLI="$<TARGET_FILE:trnsim>")
trnsim_target_options(trnsim_test_util)
# One precompiled header for every test (REUSE_FROM in trnsim_add_test): the
# headers nearly all of them include. Parsing them took 1-3 s of a test's
# compile at -O3 (of 5-13 s), 2-9 s under the sanitizers (of 10-26 s); the
# tests' objects compile in 14-17 % less CPU (docs/performance.md, "Build").
# The tests still include what they use; TRNSIM_TEST_PCH=OFF builds them
# without it.
option(TRNSIM_TEST_PCH "Compile the tests with a shared precompiled header" ON)
if(TRNSIM_TEST_PCH)
  target_precompile_headers(trnsim_test_util PRIVATE
    <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Core> <Eigen/Geometry>
    <cmath> <filesystem> <fstream> <string> <vector>)
endif()

# trnsim_add_test(NAME SOURCES a.cpp ... LIBS trnsim::env ... [LABELS e2e])
# Every test carries a CTest label: `unit` (the default: fast, run under the
# sanitizers in CI, `ctest -L unit`) or `e2e` (whole descents or CLI runs of
# tens of seconds each; `ctest -L e2e`). Label an executable e2e when its tests
# fly scenarios. With TRNSIM_BUILD_E2E_TESTS=OFF (the debug preset) the e2e
# executables are not built.
function(trnsim_add_test name)
  # ONE_PROCESS: one CTest test for the whole executable in every tree, for
  # suites whose tests share an expensive fixture (a reference campaign).
  cmake_parse_arguments(T "ONE_PROCESS" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  # Without TRNSIM_BUILD_E2E_TESTS an e2e executable is declared (later
  # target_* calls still apply) but neither built nor registered: the
  # sanitizer preset runs the unit label only.
  set(exclude "")
  if(T_LABELS STREQUAL "e2e" AND NOT TRNSIM_BUILD_E2E_TESTS)
    set(exclude EXCLUDE_FROM_ALL)
  endif()
  add_executable(test_${name} ${exclude} ${T_SOURCES})
  target_link_libraries(test_${name} PRIVATE trnsim_test_util ${T_LIBS})
  if(exclude)
    return()
  endif()
  trnsim_target_options(test_${name})
  if(TRNSIM_TEST_PCH)
    target_precompile_headers(test_${name} REUSE_FROM trnsim_test_util)
    # GCC 12 at -O3 inlines the tests' string concatenations differently with
    # the header precompiled and then reports false -Wstringop-overflow and
    # -Warray-bounds on `"'" + s + "'"` in libstdc++'s memcpy (the family of
    # GCC bug 105329, as -Wrestrict in cmake/TrnsimTargets.cmake).
    target_compile_options(test_${name} PRIVATE
      $<$<CXX_COMPILER_ID:GNU>:-Wno-stringop-overflow -Wno-array-bounds>)
  endif()
  add_dependencies(test_${name} trnsim)
  # COST orders a run without CTest's timing history (a clean checkout, as in
  # CI): the one-process suites and the e2e tests, tens of seconds each, start
  # before the unit tests, so that two at a time end together instead of one
  # long test running alone at the end.
  set(cost 1)
  if(T_ONE_PROCESS)
    set(cost 200)
  elseif(T_LABELS STREQUAL "e2e")
    set(cost 100)
  endif()
  if(TRNSIM_SANITIZE OR T_ONE_PROCESS)
    # One CTest test per executable: a suite's shared fixture (a flight plan,
    # map databases, a scene) is built once per executable instead of once
    # per test process, which the sanitizers make slow. The release tree
    # runs every test in a process of its own, but for ONE_PROCESS suites.
    add_test(NAME ${name} COMMAND test_${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT 1800 LABELS "${T_LABELS}" COST ${cost})
  else()
    gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 900 LABELS "${T_LABELS}" COST ${cost})
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(env)
add_subdirectory(render)
add_subdirectory(sensors)
add_subdirectory(nav)
add_subdirectory(trn)
add_subdirectory(sim)
add_subdirectory(hda)
add_subdirectory(apps)
add_subdirectory(docs)

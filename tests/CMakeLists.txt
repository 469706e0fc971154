include(GoogleTest)

# Real data lives beside the project (../shared/data); tests that need it skip
# with a message when it is absent.
get_filename_component(TRNSIM_SHARED_DATA_DIR ${TRNSIM_SOURCE_ROOT}/../shared/data ABSOLUTE)

add_library(trnsim_test_util STATIC test_util.cpp)
target_include_directories(trnsim_test_util PUBLIC ${TRNSIM_SOURCE_ROOT})
target_link_libraries(trnsim_test_util PUBLIC trnsim::core GTest::gtest GTest::gtest_main)
target_compile_definitions(trnsim_test_util PUBLIC
  TRNSIM_SHARED_DATA_DIR="${TRNSIM_SHARED_DATA_DIR}"
  TRNSIM_SOURCE_DIR="${TRNSIM_SOURCE_ROOT}")
target_compile_definitions(trnsim_test_util PRIVATE TRNSIM_CLI="$<TARGET_FILE:trnsim>")
trnsim_target_options(trnsim_test_util)

# trnsim_add_test(NAME SOURCES a.cpp ... LIBS trnsim::env ... [LABELS e2e])
# Every test carries a CTest label: `unit` (the default: fast, run under the
# sanitizers in CI, `ctest -L unit`) or `e2e` (whole descents or CLI runs of
# tens of seconds each; `ctest -L e2e`). Label an executable e2e when its tests
# fly scenarios. With TRNSIM_BUILD_E2E_TESTS=OFF (the debug preset) the e2e
# executables are not built.
function(trnsim_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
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
  add_dependencies(test_${name} trnsim)
  if(TRNSIM_SANITIZE)
    # One CTest test per executable: a suite's shared fixture (a flight plan,
    # map databases, a scene) is built once per executable instead of once
    # per test process, which the sanitizers make slow. The release tree
    # runs every test in a process of its own.
    add_test(NAME ${name} COMMAND test_${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT 1800 LABELS "${T_LABELS}")
  else()
    # COST orders a run without CTest's timing history (a clean checkout, as
    # in CI): the e2e tests, tens of seconds each, start before the unit
    # tests, so that two at a time end together instead of one long test
    # running alone at the end.
    set(cost 1)
    if(T_LABELS STREQUAL "e2e")
      set(cost 100)
    endif()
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

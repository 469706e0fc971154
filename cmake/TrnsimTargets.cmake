# Helpers for trnsim's own targets: warnings as errors on our code only.
set(TRNSIM_SOURCE_ROOT ${CMAKE_CURRENT_LIST_DIR}/..)
get_filename_component(TRNSIM_SOURCE_ROOT ${TRNSIM_SOURCE_ROOT} ABSOLUTE)

function(trnsim_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror -Wno-deprecated-declarations
    # GCC 12 reports false -Wrestrict on std::string concatenation at -O3 (GCC bug 105329).
    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
  if(TRNSIM_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
    # Eigen assumes glibc's 16-byte-aligned malloc except under ASan, where it
    # offsets its own allocations; Debian's static libceres (no ASan) and our
    # code then share Eigen's inline allocators with two layouts, and a
    # matrix allocated by one is freed by the other (ASan: bad-free).
    # ASan's malloc is 16-byte aligned on x86-64 as well.
    target_compile_definitions(${target} PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
  if(CMAKE_BUILD_TYPE STREQUAL "Debug")
    target_compile_definitions(${target} PRIVATE EIGEN_INITIALIZE_MATRICES_BY_NAN)
  endif()
endfunction()

# trnsim_add_library(NAME SOURCES ...): library trnsim_NAME, alias trnsim::NAME,
# includes rooted at the repository so headers read "env/gravity.h".
function(trnsim_add_library name)
  add_library(trnsim_${name} STATIC ${ARGN})
  add_library(trnsim::${name} ALIAS trnsim_${name})
  target_include_directories(trnsim_${name} PUBLIC $<BUILD_INTERFACE:${TRNSIM_SOURCE_ROOT}>)
  set_target_properties(trnsim_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  trnsim_target_options(trnsim_${name})
endfunction()

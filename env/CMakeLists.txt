# env: Moon body, gravity, terrain, sun.
set(TRNSIM_ENV_BODY_SOURCES
  moon.cpp
)
# --- gravity (gravity.h and friends) ---
set(TRNSIM_ENV_GRAVITY_SOURCES
  gravity.cpp
  gravity_builtin.cpp
  gravity_field.cpp
  gravity_sh.cpp
)
# --- terrain (terrain.h, DEM, procedural, stack, GeoTIFF) ---
set(TRNSIM_ENV_TERRAIN_SOURCES
  terrain.cpp
  geo_raster.cpp
  dem.cpp
  procedural.cpp
  world_detail.cpp
  terrain_stack.cpp
  onboard_map.cpp
)
# --- sun ---
set(TRNSIM_ENV_SUN_SOURCES
  sun.cpp
)
trnsim_add_library(env
  ${TRNSIM_ENV_BODY_SOURCES}
  ${TRNSIM_ENV_GRAVITY_SOURCES}
  ${TRNSIM_ENV_TERRAIN_SOURCES}
  ${TRNSIM_ENV_SUN_SOURCES}
)
target_link_libraries(trnsim_env PUBLIC trnsim::core PRIVATE GDAL::GDAL)

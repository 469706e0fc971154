trnsim_add_test(env_moon SOURCES moon_test.cpp LIBS trnsim::env)
# --- gravity tests ---
trnsim_add_test(env_gravity SOURCES gravity_test.cpp LIBS trnsim::env)
# --- terrain tests ---
trnsim_add_test(env_terrain_raster SOURCES terrain_raster_test.cpp LIBS trnsim::env)
trnsim_add_test(env_terrain_procedural SOURCES terrain_procedural_test.cpp LIBS trnsim::env)
# The DEM test writes LOLA-like fixtures with GDAL directly.
trnsim_add_test(env_terrain_dem SOURCES terrain_dem_test.cpp LIBS trnsim::env GDAL::GDAL)
trnsim_add_test(env_terrain_stack SOURCES terrain_stack_test.cpp LIBS trnsim::env)
trnsim_add_test(env_world_detail SOURCES world_detail_test.cpp LIBS trnsim::env)
# --- sun tests ---
trnsim_add_test(env_sun SOURCES sun_test.cpp LIBS trnsim::env)

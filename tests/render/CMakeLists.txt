# tests for render/.
# --- ray-march and terrain map ---
trnsim_add_test(ray_march SOURCES ray_march_test.cpp LIBS trnsim::render)
trnsim_add_test(terrain_map SOURCES terrain_map_test.cpp LIBS trnsim::render)
# --- Embree scene ---
trnsim_add_test(embree_scene SOURCES embree_scene_test.cpp LIBS trnsim::render)
# --- renderer ---
trnsim_add_test(photometry SOURCES photometry_test.cpp LIBS trnsim::render)
if(TRNSIM_HAS_EGL)  # the EGL renderer is optional (see the top-level CMakeLists.txt)
  trnsim_add_test(gl_renderer SOURCES gl_renderer_test.cpp LIBS trnsim::render)
endif()
trnsim_add_test(terrain_mesh SOURCES terrain_mesh_test.cpp LIBS trnsim::render)
trnsim_add_test(raycast_renderer SOURCES raycast_renderer_test.cpp LIBS trnsim::render)
# --- frame scenes over a world ---
trnsim_add_test(detail_scene SOURCES detail_scene_test.cpp LIBS trnsim::render)

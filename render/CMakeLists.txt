# render module. Each area lists its own sources below.
# --- ray-march reference caster and terrain map (sensors area) ---
set(TRNSIM_RENDER_RAYMARCH_SOURCES
  ray_march.cpp
  terrain_map.cpp
)
# --- Embree scene (lidar area) ---
set(TRNSIM_RENDER_EMBREE_SOURCES
)
# --- EGL/OpenGL renderer and photometry (camera area) ---
set(TRNSIM_RENDER_GL_SOURCES
)
trnsim_add_library(render
  ${TRNSIM_RENDER_RAYMARCH_SOURCES}
  ${TRNSIM_RENDER_EMBREE_SOURCES}
  ${TRNSIM_RENDER_GL_SOURCES}
)
target_link_libraries(trnsim_render PUBLIC trnsim::env trnsim::core)

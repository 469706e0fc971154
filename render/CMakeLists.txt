# render module.
# --- ray-march reference caster and terrain map ---
set(TRNSIM_RENDER_RAYMARCH_SOURCES
  ray_march.cpp
  terrain_map.cpp
)
# --- Embree scene ---
set(TRNSIM_RENDER_EMBREE_SOURCES
  embree_scene.cpp
  detail_scene.cpp
)
# --- EGL/OpenGL renderer and photometry ---
set(TRNSIM_RENDER_GL_SOURCES
  photometry.cpp
  scene_renderer.cpp
  terrain_mesh.cpp
  gl_renderer.cpp
  raycast_renderer.cpp
  image_io.cpp
)
trnsim_add_library(render
  ${TRNSIM_RENDER_RAYMARCH_SOURCES}
  ${TRNSIM_RENDER_EMBREE_SOURCES}
  ${TRNSIM_RENDER_GL_SOURCES}
)
target_link_libraries(trnsim_render PUBLIC trnsim::env trnsim::core)
# --- Embree scene: Embree stays private to render ---
target_link_libraries(trnsim_render PRIVATE embree)
# --- EGL/OpenGL renderer and photometry: EGL, GL and GDAL stay private ---
target_link_libraries(trnsim_render PRIVATE GDAL::GDAL fmt::fmt)
# EGL is optional (TRNSIM_WITH_EGL, detected at configure time in the top-level
# CMakeLists.txt): without it gl_renderer.cpp builds only the config and the
# factories, which throw "built without EGL", and the ray-cast camera remains.
if(TRNSIM_HAS_EGL)
  target_link_libraries(trnsim_render PRIVATE OpenGL::EGL OpenGL::OpenGL)
  # On gl_renderer.cpp alone (HasEglRenderer() tells the rest): the other
  # objects are then the same with and without EGL.
  set_source_files_properties(gl_renderer.cpp PROPERTIES COMPILE_DEFINITIONS TRNSIM_HAS_EGL=1)
endif()

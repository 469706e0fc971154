# tests for hda/.
trnsim_add_test(hda SOURCES hda_test.cpp LIBS trnsim::hda trnsim::env)
# --- against truth over seeds of rocky procedural terrain (ray casting) ---
trnsim_add_test(hda_seeds SOURCES hda_seeds_test.cpp
  LIBS trnsim::hda trnsim::sensors trnsim::render trnsim::env LABELS e2e)

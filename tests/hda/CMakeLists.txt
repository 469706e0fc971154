# tests for hda/.
trnsim_add_test(hda SOURCES hda_test.cpp LIBS trnsim::hda trnsim::env)

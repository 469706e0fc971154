trnsim_add_test(core_config SOURCES config_test.cpp LIBS trnsim::core)
trnsim_add_test(core_rng SOURCES rng_test.cpp LIBS trnsim::core)
trnsim_add_test(core_frames SOURCES frames_test.cpp LIBS trnsim::core)
trnsim_add_test(core_output SOURCES output_test.cpp LIBS trnsim::core)

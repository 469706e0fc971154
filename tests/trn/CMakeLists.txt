# tests for trn/.
trnsim_add_test(trn_registration SOURCES registration_test.cpp LIBS trnsim::trn)
trnsim_add_test(trn_robustness SOURCES robustness_test.cpp LIBS trnsim::trn)
trnsim_add_test(trn_map_io SOURCES map_io_test.cpp LIBS trnsim::trn nlohmann_json::nlohmann_json)

# tests for trn/.
trnsim_add_test(trn_registration SOURCES registration_test.cpp LIBS trnsim::trn)
trnsim_add_test(trn_robustness SOURCES robustness_test.cpp LIBS trnsim::trn)

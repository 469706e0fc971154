# tests for sim/ and guidance/ (descent area)
trnsim_add_test(sim_integrator SOURCES integrator_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_vehicle SOURCES vehicle_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_guidance SOURCES guidance_test.cpp LIBS trnsim::guidance)
trnsim_add_test(sim_descent SOURCES descent_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_run_cli SOURCES run_cli_test.cpp LIBS trnsim::sim nlohmann_json::nlohmann_json
  LABELS e2e)
target_compile_definitions(test_sim_run_cli PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
# --- camera (camera area) ---
trnsim_add_test(sim_camera_model SOURCES camera_model_test.cpp LIBS trnsim::sim nlohmann_json::nlohmann_json)
# --- scenario reference values and config.resolved.yaml as a replay ---
trnsim_add_test(sim_scenario_reference SOURCES scenario_reference_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_replay SOURCES replay_test.cpp LIBS trnsim::sim nlohmann_json::nlohmann_json
  LABELS e2e)
target_compile_definitions(test_sim_replay PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")

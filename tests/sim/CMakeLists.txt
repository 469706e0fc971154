# tests for sim/ and guidance/
trnsim_add_test(sim_integrator SOURCES integrator_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_vehicle SOURCES vehicle_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_guidance SOURCES guidance_test.cpp LIBS trnsim::guidance)
trnsim_add_test(sim_descent SOURCES descent_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_run_cli SOURCES run_cli_test.cpp LIBS trnsim::sim nlohmann_json::nlohmann_json
  LABELS e2e)
target_compile_definitions(test_sim_run_cli PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
# --- camera ---
trnsim_add_test(sim_camera_model SOURCES camera_model_test.cpp LIBS trnsim::sim nlohmann_json::nlohmann_json)
trnsim_add_test(sim_loop SOURCES loop_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_scheduler SOURCES scheduler_test.cpp LIBS trnsim::sim)
# --- golden digests and config.resolved.yaml as a replay, from one run of each scenario ---
trnsim_add_test(sim_golden SOURCES golden_test.cpp LIBS trnsim::core nlohmann_json::nlohmann_json
  LABELS e2e)
target_compile_definitions(test_sim_golden PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_definitions(test_sim_golden PRIVATE TRNSIM_GOLDEN_BUILD)
endif()
trnsim_add_test(sim_lidar_models SOURCES lidar_models_test.cpp LIBS trnsim::sim)
trnsim_add_test(sim_streaming SOURCES streaming_test.cpp LIBS trnsim::core LABELS e2e)
target_compile_definitions(test_sim_streaming PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
# --- scenario reference values ---
trnsim_add_test(sim_scenario_reference SOURCES scenario_reference_test.cpp LIBS trnsim::sim)
# --- montecarlo ---
trnsim_add_test(sim_montecarlo SOURCES montecarlo_test.cpp LIBS trnsim::montecarlo
  nlohmann_json::nlohmann_json)
# One process: its tests compare their campaigns with one reference campaign.
trnsim_add_test(sim_mc_cli ONE_PROCESS SOURCES mc_cli_test.cpp LIBS trnsim::core
  nlohmann_json::nlohmann_json LABELS e2e)
target_compile_definitions(test_sim_mc_cli PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
# --- kill-safety: trnsim run killed with SIGKILL, rerun into the same folder ---
trnsim_add_test(sim_kill_safety SOURCES kill_safety_test.cpp LIBS trnsim::core LABELS e2e)
target_compile_definitions(test_sim_kill_safety PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
# --- nav: the closed loop on the navigation filter ---
trnsim_add_test(sim_closed_loop SOURCES closed_loop_test.cpp LIBS trnsim::core nlohmann_json::nlohmann_json
  LABELS e2e)
trnsim_add_test(sim_faults SOURCES faults_test.cpp LIBS trnsim::sim)
# --- trn in the loop: the navigation filter fusing the fixes (closed_loop_lsam_trn) ---
trnsim_add_test(sim_closed_loop_trn SOURCES closed_loop_trn_test.cpp LIBS trnsim::core
  nlohmann_json::nlohmann_json LABELS e2e)
# --- trn: the TRN model along nominal_lsam_trn ---
trnsim_add_test(sim_trn_model SOURCES trn_model_test.cpp LIBS trnsim::sim LABELS e2e)
# --- hazard detection and avoidance in the loop (a whole descent) ---
trnsim_add_test(sim_hda_loop SOURCES hda_loop_test.cpp LIBS trnsim::env nlohmann_json::nlohmann_json
  LABELS e2e)
# --- the in-loop hazard map on a navigation estimate with a known error ---
trnsim_add_test(sim_hda_model SOURCES hda_model_test.cpp LIBS trnsim::sim)
# --- frame scenes over a world: every sensor path sees the same surface ---
trnsim_add_test(sim_frame_terrain SOURCES frame_terrain_test.cpp LIBS trnsim::sim)
# --- the south-polar descent over a world ---
trnsim_add_test(sim_south_pole SOURCES south_pole_test.cpp LIBS trnsim::core
  nlohmann_json::nlohmann_json LABELS e2e)
target_compile_definitions(test_sim_south_pole PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")

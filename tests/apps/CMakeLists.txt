# tests for apps/.
# --- report ---
trnsim_add_test(report SOURCES report_test.cpp)
# --- gravity ---
trnsim_add_test(gravity_cli SOURCES gravity_cli_test.cpp LIBS trnsim::env nlohmann_json::nlohmann_json)
# --- terrain ---
trnsim_add_test(terrain_cli SOURCES terrain_cli_test.cpp LIBS trnsim::env nlohmann_json::nlohmann_json)
# --- render ---
trnsim_add_test(render_cli SOURCES render_cli_test.cpp LIBS trnsim::render trnsim::env nlohmann_json::nlohmann_json)
# --- lidar ---
trnsim_add_test(lidar_cli SOURCES lidar_cli_test.cpp LIBS trnsim::sensors trnsim::env nlohmann_json::nlohmann_json
  LABELS e2e)
target_compile_definitions(test_lidar_cli PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
# --- render on the README's example site and along a scenario (slow) ---
trnsim_add_test(render_site_cli SOURCES render_site_cli_test.cpp LIBS trnsim::core
  nlohmann_json::nlohmann_json LABELS e2e)
# --- bad input across the readers (docs/robustness.md, one CLI call per row) ---
# (e2e: 45 CLI runs, about 4 s of CPU; kept out of the sanitizer job's `unit` label)
trnsim_add_test(bad_input_cli SOURCES bad_input_cli_test.cpp
  LIBS trnsim::sensors trnsim::render trnsim::core LABELS e2e)
target_compile_definitions(test_bad_input_cli PRIVATE TRNSIM_CLI_PATH="$<TARGET_FILE:trnsim>")
# --- trn: map, register, fix ---
trnsim_add_test(trn_cli SOURCES trn_cli_test.cpp LIBS trnsim::render nlohmann_json::nlohmann_json)
# --- hda: frames of `trnsim lidar` into hazard maps ---
trnsim_add_test(hda_cli SOURCES hda_cli_test.cpp LIBS trnsim::sensors trnsim::env nlohmann_json::nlohmann_json
  LABELS e2e)
# --- a world with procedural detail: regions, features, frames at two heights ---
trnsim_add_test(world_cli SOURCES world_cli_test.cpp LIBS trnsim::render trnsim::env
  nlohmann_json::nlohmann_json LABELS e2e)

# tests for apps/. Each area adds its own tests below.
# --- report (sensors area) ---
trnsim_add_test(report SOURCES report_test.cpp)

trnsim_add_test(env_moon SOURCES moon_test.cpp LIBS trnsim::env)
# --- gravity tests ---
# --- terrain tests ---
# --- sun tests ---

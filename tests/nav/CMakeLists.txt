# tests for nav/.
# --- filter: the EKF on synthetic measurements, its configuration ---
trnsim_add_test(nav_ekf SOURCES ekf_test.cpp LIBS trnsim::nav trnsim::env)
# --- smoother: the sliding-window smoother against the EKF and the batch ---
trnsim_add_test(nav_smoother SOURCES smoother_test.cpp LIBS trnsim::nav trnsim::env)

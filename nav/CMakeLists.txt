# nav: the navigation interface of the flight software (measurements in, estimate out).
trnsim_add_library(nav
  nav_source.cpp
)
target_link_libraries(trnsim_nav PUBLIC trnsim::core)
# --- filter: the navigation filter (nav_filter.h) and its EKF ---
target_sources(trnsim_nav PRIVATE nav_filter.cpp ekf.cpp)
target_link_libraries(trnsim_nav PUBLIC trnsim::env PRIVATE fmt::fmt)
# --- smoother: the sliding-window smoother (smoother.h); Ceres stays inside smoother.cpp ---
find_package(Ceres REQUIRED)
target_sources(trnsim_nav PRIVATE nav_models.cpp smoother.cpp make_nav_filter.cpp reacquire.cpp)
target_link_libraries(trnsim_nav PRIVATE Ceres::ceres)

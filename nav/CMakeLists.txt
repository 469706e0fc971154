# nav: the navigation interface of the flight software (measurements in, estimate out).
trnsim_add_library(nav
  nav_source.cpp
)
target_link_libraries(trnsim_nav PUBLIC trnsim::core)

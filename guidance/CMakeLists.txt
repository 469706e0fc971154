#guidance : phase sequence names and the powered - descent guidance laws.
trnsim_add_library(guidance descent_guidance.cpp phase.cpp)
    target_link_libraries(trnsim_guidance PUBLIC trnsim::env trnsim::core PRIVATE fmt::fmt)

# Hardware abstraction: interfaces in include/hal, one folder per backend.
add_library(hal STATIC src/interfaces.cpp)
target_include_directories(hal PUBLIC include)
target_link_libraries(hal PUBLIC can_protocol)
swarm_freestanding(hal)

# Simulator backend: fixed-capacity mailboxes the host fills between steps. Allocation-free
# (send/receive run inside firmware steps), so it also builds for the target, where it
# serves trace replay.
add_library(hal_sim STATIC sim/src/sim_can_port.cpp)
target_include_directories(hal_sim PUBLIC sim/include)
target_link_libraries(hal_sim PUBLIC hal)
swarm_freestanding(hal_sim)

# The host simulator: world model, CAN bus model, scenario files, lockstep runner.
add_library(sim_host STATIC
  src/rng.cpp
  src/scenario.cpp
  src/world.cpp
  src/can_bus.cpp
  src/candump_log.cpp
)
target_include_directories(sim_host PUBLIC include)
find_package(tomlplusplus REQUIRED)
target_link_libraries(sim_host PUBLIC firmware hal_sim can_protocol PRIVATE tomlplusplus::tomlplusplus)
swarm_host(sim_host)

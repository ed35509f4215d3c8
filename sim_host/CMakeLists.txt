# The host simulator: world model, CAN bus model, scenario files, lockstep runner.
add_library(sim_host STATIC
  src/rng.cpp
  src/scenario.cpp
  src/world.cpp
  src/can_bus.cpp
  src/candump_log.cpp
  src/agent_setup.cpp
  src/simulation.cpp
  src/run_recorder.cpp
  src/run.cpp
  src/mission_metrics.cpp
)
target_include_directories(sim_host PUBLIC include)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
target_link_libraries(sim_host PUBLIC firmware hal_sim can_protocol nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus)
swarm_host(sim_host)

find_package(CLI11 REQUIRED)
add_executable(swarm_sim app/swarm_sim.cpp)
target_link_libraries(swarm_sim PRIVATE sim_host CLI11::CLI11)
swarm_host(swarm_sim)

# The host simulator: world model, CAN bus model, scenario files, lockstep runner.
add_library(sim_host STATIC
  src/rng.cpp
  src/scenario.cpp
  src/fault_scenario.cpp
  src/fault_injector.cpp
  src/world.cpp
  src/can_bus.cpp
  src/fd_frame_bits.cpp
  src/candump_log.cpp
  src/agent_setup.cpp
  src/simulation.cpp
  src/worker_pool.cpp
  src/run_recorder.cpp
  src/run.cpp
  src/run_outputs.cpp
  src/interrupt.cpp
  src/sha256.cpp
  src/hashed_file.cpp
  src/mission_metrics.cpp
  src/streaming_stats.cpp
  src/diagnostics_json.cpp
  src/firmware_parameters.cpp
)
target_include_directories(sim_host PUBLIC include)
# The build's version and git commit, for the run identity (sim_host/run_outputs.hpp):
# regenerated at every build, rewritten only when it changes.
set(SWARM_VERSION_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_target(swarm_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${SWARM_VERSION_DIR}/sim_host/version.hpp -DVERSION=${PROJECT_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/SwarmVersion.cmake
  BYPRODUCTS ${SWARM_VERSION_DIR}/sim_host/version.hpp
  VERBATIM)
add_dependencies(sim_host swarm_version)
target_include_directories(sim_host PRIVATE ${SWARM_VERSION_DIR})
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
target_link_libraries(sim_host PUBLIC firmware hal_sim can_protocol nlohmann_json::nlohmann_json
  Threads::Threads
  PRIVATE candump_format cli_text tomlplusplus::tomlplusplus)
swarm_host(sim_host)

find_package(CLI11 REQUIRED)
add_executable(swarm_sim app/swarm_sim.cpp)
target_link_libraries(swarm_sim PRIVATE sim_host cli_text CLI11::CLI11)
swarm_host(swarm_sim)

# Processor-in-the-loop traces (docs/MCU.md): recorder, readers, comparison, host replay; the
# recorder and checker tools the mcu tests run (tests/mcu).
add_library(sim_host_pil STATIC src/pil.cpp)
target_link_libraries(sim_host_pil PUBLIC sim_host pil)
swarm_host(sim_host_pil)
add_executable(swarm_pil_record app/swarm_pil_record.cpp)
target_link_libraries(swarm_pil_record PRIVATE sim_host_pil cli_text CLI11::CLI11)
swarm_host(swarm_pil_record)
add_executable(swarm_pil_check app/swarm_pil_check.cpp)
target_link_libraries(swarm_pil_check PRIVATE sim_host_pil cli_text CLI11::CLI11)
swarm_host(swarm_pil_check)

# Live modes over SocketCAN (docs/HOSTED_NODES.md): mirror to an interface,
# hosted nodes (plant link, lockstep master, node runtime) and the swarm_node executable.
add_library(sim_hosted STATIC
  src/plant_link.cpp
  src/hosted_node.cpp
  src/lockstep.cpp
  src/socketcan_link.cpp
  src/live_run.cpp
)
target_link_libraries(sim_hosted PUBLIC sim_host hal_linux pil)
swarm_host(sim_hosted)
target_link_libraries(swarm_sim PRIVATE sim_hosted)
add_executable(swarm_node app/swarm_node.cpp)
target_link_libraries(swarm_node PRIVATE sim_hosted cli_text CLI11::CLI11)
swarm_host(swarm_node)

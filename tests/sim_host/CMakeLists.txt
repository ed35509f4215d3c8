# tests/sim_host

# CAN bus model and candump log writer
swarm_gtest(can_bus_test unit can_bus_test.cpp)
target_link_libraries(can_bus_test PRIVATE sim_host)
swarm_gtest(candump_log_test unit candump_log_test.cpp)
target_link_libraries(candump_log_test PRIVATE sim_host)

# Random numbers, scenario files, world model
swarm_gtest(rng_test unit rng_test.cpp)
target_link_libraries(rng_test PRIVATE sim_host)
swarm_gtest(scenario_test unit scenario_test.cpp)
target_link_libraries(scenario_test PRIVATE sim_host cli_text)
target_compile_definitions(scenario_test PRIVATE SWARM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
swarm_gtest(firmware_parameters_test unit firmware_parameters_test.cpp)
target_link_libraries(firmware_parameters_test PRIVATE sim_host)
target_compile_definitions(firmware_parameters_test PRIVATE
  SWARM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
swarm_gtest(world_test unit world_test.cpp)
target_link_libraries(world_test PRIVATE sim_host)

# Streaming statistics of the mission metrics
swarm_gtest(streaming_stats_test unit streaming_stats_test.cpp)
target_link_libraries(streaming_stats_test PRIVATE sim_host)

# Command-line overrides of scenario keys, checked as the file's values
swarm_gtest(scenario_override_test unit scenario_override_test.cpp)
target_link_libraries(scenario_override_test PRIVATE sim_host)

# SHA-256 on the SHA instructions and portable, against FIPS 180-4 and OpenSSL's libcrypto
swarm_gtest(sha256_test unit sha256_test.cpp)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
target_link_libraries(sha256_test PRIVATE sim_host OpenSSL::Crypto)

# Run outputs: SHA-256, run identity, manifest, stale files, interrupted runs
swarm_gtest(run_outputs_test unit run_outputs_test.cpp)
target_link_libraries(run_outputs_test PRIVATE sim_host)
target_compile_definitions(run_outputs_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           SWARM_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")

# Fault injection: loss models against the analytic Gilbert-Elliott figures, bus-side faults
# and error counters, crash and sensor faults, [[fault]] validation, determinism, metrics
swarm_gtest(fault_test unit fault_test.cpp)
target_link_libraries(fault_test PRIVATE sim_host)
target_compile_definitions(fault_test PRIVATE SWARM_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")

# The simulator's worker pool: exactly-once ranges for any thread count and grain, exceptions
swarm_gtest(worker_pool_test unit worker_pool_test.cpp)
target_link_libraries(worker_pool_test PRIVATE sim_host)

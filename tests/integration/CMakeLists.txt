# Whole-system runs: firmware instances on the simulated bus, flying scenario files.
swarm_gtest(integration_test integration
  v_flight_test.cpp
  determinism_test.cpp
  dfrpsr_test.cpp
  gap_class_test.cpp
)
target_link_libraries(integration_test PRIVATE sim_host)
target_compile_definitions(integration_test PRIVATE
  SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")

include(GoogleTest)

# Registers a GoogleTest binary with CTest, every test case labelled.
function(swarm_gtest name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  swarm_host(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(can_protocol)
add_subdirectory(sim_host)
add_subdirectory(firmware)
add_subdirectory(integration)
add_subdirectory(tooling)
add_subdirectory(no_heap)
add_subdirectory(lint)

# Quality of Turn-Back's registration against the optimal assignment (docs/REGISTRATION.md).
#   registration_oracle   host-only: Hungarian method, brute force, random queue-to-V instances
#   hungarian_test        unit: the oracle against known cases and brute force
#   registration_quality_test
#                         integration: 1000 random instances, TPS-RPM vs Hungarian; writes
#                         ${CMAKE_BINARY_DIR}/registration_quality.md
#   registration_no_heap_test
#                         unit: the registration allocates nothing (needs tests/no_heap first)
add_library(registration_oracle STATIC hungarian.cpp instances.cpp)
target_include_directories(registration_oracle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
swarm_host(registration_oracle)

swarm_gtest(hungarian_test unit hungarian_test.cpp)
target_link_libraries(hungarian_test PRIVATE registration_oracle)

add_executable(registration_quality_test registration_quality_test.cpp)
target_link_libraries(registration_quality_test PRIVATE registration_oracle firmware
                                                        GTest::gtest_main)
swarm_host(registration_quality_test)
target_compile_definitions(registration_quality_test PRIVATE
  SWARM_QUALITY_REPORT="${CMAKE_BINARY_DIR}/registration_quality.md"
  $<$<BOOL:${SWARM_SANITIZE}>:SWARM_SANITIZE=1>)
gtest_discover_tests(registration_quality_test
  PROPERTIES LABELS integration TIMEOUT 600 DISCOVERY_TIMEOUT 60)

# No heap inside the registration (allocation counter of tests/no_heap; nothing under
# SWARM_SANITIZE, where swarm_no_heap_test() registers nothing).
swarm_no_heap_test(registration_no_heap_test registration_no_heap_test.cpp)
if(TARGET registration_no_heap_test)
  target_link_libraries(registration_no_heap_test PRIVATE registration_oracle firmware)
endif()

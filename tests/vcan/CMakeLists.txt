# SocketCAN: the Linux backend, mirror mode and hosted-nodes mode (docs/HOSTED_NODES.md).
#
# label unit: what needs no CAN in the kernel (plant-link layout, SYNC clock, the whole
# hosted lockstep through an in-process link, port error messages).
swarm_gtest(plant_link_test unit plant_link_test.cpp)
target_link_libraries(plant_link_test PRIVATE sim_hosted)
swarm_gtest(hosted_lockstep_test unit lockstep_test.cpp)
target_link_libraries(hosted_lockstep_test PRIVATE sim_hosted)
target_compile_definitions(hosted_lockstep_test PRIVATE
  SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")
swarm_gtest(linux_clocks_test unit clocks_test.cpp port_open_test.cpp)
target_link_libraries(linux_clocks_test PRIVATE hal_linux)

# label vcan: on real SocketCAN interfaces, inside user-mode Linux where the kernel has no CAN
# (tools/vcan_run). One guest boot runs every check (suite.sh) and leaves a verdict per check;
# the vcan.* tests below report those verdicts one by one.
add_executable(vcan_port_test vcan_port_test.cpp)
target_link_libraries(vcan_port_test PRIVATE hal_linux can_protocol GTest::gtest_main)
swarm_host(vcan_port_test)
add_executable(attack_frames attack_frames.cpp)
target_link_libraries(attack_frames PRIVATE can_protocol candump_format)
swarm_host(attack_frames)
add_executable(preempt_filter preempt_filter.cpp)
target_link_libraries(preempt_filter PRIVATE can_protocol candump_format)
swarm_host(preempt_filter)

# The reference flight of the hosted-nodes check: the DFRPSR paper's run.
set(SWARM_VCAN_REFERENCE ${PROJECT_SOURCE_DIR}/scenarios/paper.toml CACHE FILEPATH
    "Scenario the vcan suite flies with one process per agent and compares to the in-process run")
set(vcan_out ${CMAKE_CURRENT_BINARY_DIR}/suite)
set(vcan_checks port cli mirror hosted_equal bad_input node_killed node_loss_allowed leader_killed
    interrupt secured_hosted secured_attacks)
add_test(NAME vcan.suite
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_suite.sh ${vcan_out} ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${SWARM_VCAN_REFERENCE} ${vcan_checks})
set_tests_properties(vcan.suite PROPERTIES LABELS vcan TIMEOUT 1800 FIXTURES_SETUP vcan_suite)
foreach(check IN LISTS vcan_checks)
  add_test(NAME vcan.${check} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/verdict.sh ${vcan_out} ${check})
  set_tests_properties(vcan.${check} PROPERTIES LABELS vcan TIMEOUT 30 FIXTURES_REQUIRED vcan_suite)
endforeach()

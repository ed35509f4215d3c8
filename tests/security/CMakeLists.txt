# tests/security: issue 12 outside the controller: the swarm key of scenarios and images,
# fw::FrameSecurity, swarm_decode --key, the bus-cost counter.

# fw::FrameSecurity: seal and open branches, the attacks of the issue at the frame level.
swarm_gtest(frame_security_test unit frame_security_test.cpp)
target_link_libraries(frame_security_test PRIVATE firmware can_protocol)

# The [security] table of scenario files: key file reading and its errors.
swarm_gtest(scenario_key_test unit scenario_key_test.cpp)
target_link_libraries(scenario_key_test PRIVATE sim_host)

find_program(SWARM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

# swarm_decode --key on a log of secured traffic with the issue's attacks, and bad key files.
add_executable(write_secured_log write_secured_log.cpp)
target_link_libraries(write_secured_log PRIVATE firmware candump_format can_protocol)
swarm_host(write_secured_log)
add_test(NAME security.swarm_decode_key
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/decode_key_test.py
                 --decoder $<TARGET_FILE:swarm_decode> --writer $<TARGET_FILE:write_secured_log>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/decode_key)
set_tests_properties(security.swarm_decode_key PROPERTIES LABELS integration
                     FIXTURES_SETUP swarm_secured_log)
# (tests/tooling decodes the same log independently with python-can + canmatrix.)

# The key of a scenario is never printed or logged; a bad key file stops the run at start.
add_test(NAME security.key_not_logged
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/key_not_logged_test.py
                 --sim $<TARGET_FILE:swarm_sim> --scenario ${PROJECT_SOURCE_DIR}/scenarios/v_flight_5.toml
                 --node $<TARGET_FILE:swarm_node>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/key_not_logged)
set_tests_properties(security.key_not_logged PROPERTIES LABELS integration)

# The image key slot (images/key_slot.cpp) provisioned by tools/provision_key.py, on a host
# build of the slot.
add_executable(key_slot_probe key_slot_probe.cpp ${PROJECT_SOURCE_DIR}/images/key_slot.cpp)
target_include_directories(key_slot_probe PRIVATE ${PROJECT_SOURCE_DIR}/images)
target_link_libraries(key_slot_probe PRIVATE can_protocol)
swarm_host(key_slot_probe)
add_test(NAME security.key_slot
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/key_slot_test.py
                 --probe $<TARGET_FILE:key_slot_probe> --tool ${PROJECT_SOURCE_DIR}/tools/provision_key.py
                 --work ${CMAKE_CURRENT_BINARY_DIR}/key_slot)
set_tests_properties(security.key_slot PROPERTIES LABELS unit)

# The CAN FD bit counter of the simulated bus and the bus-cost table (sim_host).
swarm_gtest(fd_bits_test unit fd_bits_test.cpp)
target_link_libraries(fd_bits_test PRIVATE sim_host)

# The issue's attacks on the whole swarm (an attacker injected on the simulated bus): with the
# key rejected, counted, trace identical; without it the trajectory changes. Tests are named
# SwarmAttack.* (ctest -R SwarmAttack).
swarm_gtest(swarm_attack_test integration swarm_attack_test.cpp)
target_link_libraries(swarm_attack_test PRIVATE sim_host firmware can_protocol)
# attack_set.hpp: the forgeries' CAN FD dress, shared with the vcan attacker
target_include_directories(swarm_attack_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/vcan)
target_compile_definitions(swarm_attack_test
                           PRIVATE SWARM_SECURED_SCENARIO="${PROJECT_SOURCE_DIR}/scenarios/secured_v_flight_5.toml")

# frames.log of a keyed run in candump -L CAN FD form: python-can reads it, swarm_decode
# with and without --key decodes it, a flipped MAC bit fails exactly its frame.
add_test(NAME security.secured_frames_log
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/secured_log_test.py
                 --sim $<TARGET_FILE:swarm_sim> --decoder $<TARGET_FILE:swarm_decode>
                 --scenario ${PROJECT_SOURCE_DIR}/scenarios/secured_v_flight_5.toml
                 --key ${PROJECT_SOURCE_DIR}/scenarios/keys/test_swarm.key
                 --work ${CMAKE_CURRENT_BINARY_DIR}/secured_frames_log)
set_tests_properties(security.secured_frames_log PROPERTIES LABELS integration)

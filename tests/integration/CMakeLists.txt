# Whole-system runs: firmware instances on the simulated bus, flying scenario files.
swarm_gtest(integration_test integration
  v_flight_test.cpp
  determinism_test.cpp
  bus_bits_test.cpp
  dfrpsr_test.cpp
  gap_class_test.cpp
  leader_election_test.cpp
  membership_test.cpp
  failsafe_test.cpp
  frame_loss_test.cpp
  held_vehicle_test.cpp
  dead_end_test.cpp
  face_side_test.cpp
  separation_test.cpp
  reported_passages_test.cpp
  stuck_in_queue_test.cpp
)
target_link_libraries(integration_test PRIVATE sim_host candump_format)
target_compile_definitions(integration_test PRIVATE
  SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out"
  $<$<BOOL:${SWARM_SANITIZE}>:SWARM_SANITIZE=1>)

# The bit-for-bit guard of refactors (tools/output_digests.py): every scenario in scenarios/
# with both algorithms, and the mcu tests' PIL traces, against tests/data/output_digests.json.
# A deliberate behaviour change regenerates the fixture with --update (the commit says why).
# Not under the sanitizers (asan preset): 40 runs under ASan cost minutes of CI for a check
# the default build already makes.
if(NOT SWARM_SANITIZE)
  find_program(SWARM_DIGEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  add_test(NAME integration.output_digests
           COMMAND ${SWARM_DIGEST_PYTHON} ${PROJECT_SOURCE_DIR}/tools/output_digests.py --check
                   --sim $<TARGET_FILE:swarm_sim> --pil-record $<TARGET_FILE:swarm_pil_record>
                   --scenarios ${PROJECT_SOURCE_DIR}/scenarios
                   --fixture ${PROJECT_SOURCE_DIR}/tests/data/output_digests.json
                   --work ${CMAKE_CURRENT_BINARY_DIR} -j 2)
  set_tests_properties(integration.output_digests PROPERTIES LABELS integration TIMEOUT 900
                       PROCESSORS 2)
endif()

# The fault table of docs/ALGORITHM.md ("Leader loss") is written by tools/leader_loss_table.py
# from every scenarios/fault_*.toml; this fails when the doc is stale (about 30 s: 14 runs).
if(NOT SWARM_SANITIZE)
  add_test(NAME docs.fault_table_up_to_date
           COMMAND ${SWARM_DIGEST_PYTHON} ${PROJECT_SOURCE_DIR}/tools/leader_loss_table.py --check
                   --sim $<TARGET_FILE:swarm_sim>)
  set_tests_properties(docs.fault_table_up_to_date PROPERTIES LABELS integration TIMEOUT 300)
endif()

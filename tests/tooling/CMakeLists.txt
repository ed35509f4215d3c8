# tests/tooling: the host tools (candump format, swarm_decode, swarm_dbc artefacts) and the
# independent python-can + canmatrix cross-check of the decoder.
include(${CMAKE_CURRENT_SOURCE_DIR}/SwarmPythonDecodeTest.cmake)

swarm_gtest(tooling_tests unit candump_format_test.cpp decode_output_test.cpp decode_input_test.cpp)
target_link_libraries(tooling_tests PRIVATE candump_format swarm_decode_output can_protocol)

# A sample log written through our encoder and format_candump_line, then cross-checked.
add_executable(write_sample_log write_sample_log.cpp)
target_link_libraries(write_sample_log PRIVATE candump_format can_protocol)
swarm_host(write_sample_log)

set(SWARM_SAMPLE_LOG ${CMAKE_CURRENT_BINARY_DIR}/sample.log)
add_test(NAME tooling.write_sample_log COMMAND write_sample_log ${SWARM_SAMPLE_LOG})
set_tests_properties(tooling.write_sample_log PROPERTIES LABELS integration
                     FIXTURES_SETUP swarm_sample_log)
swarm_python_decode_test(tooling.decode_sample_log_with_python ${SWARM_SAMPLE_LOG}
                         FIXTURES_REQUIRED swarm_sample_log)

# A log of secured CAN FD traffic (tests/security, security.swarm_decode_key writes it).
swarm_python_decode_test(security.decode_secured_log_with_python
                         ${PROJECT_BINARY_DIR}/tests/security/decode_key/secured.log
                         FIXTURES_REQUIRED swarm_secured_log)

# swarm_decode's command line: exit codes, stdin, malformed lines, --summary.
add_test(NAME tooling.swarm_decode_cli
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/swarm_decode_cli_test.py
                 --decoder $<TARGET_FILE:swarm_decode> --dbc-tool $<TARGET_FILE:swarm_dbc>
                 --log ${SWARM_SAMPLE_LOG})
set_tests_properties(tooling.swarm_decode_cli PROPERTIES LABELS integration
                     FIXTURES_REQUIRED swarm_sample_log)

# The simulator's own log of the reference scenario, decoded by python-can + canmatrix with our
# DBC and compared signal by signal with swarm_decode.
set(SWARM_REFERENCE_RUN ${CMAKE_CURRENT_BINARY_DIR}/reference_run)
add_test(NAME tooling.simulate_reference
         COMMAND swarm_sim --scenario ${PROJECT_SOURCE_DIR}/scenarios/paper.toml
                 --out ${SWARM_REFERENCE_RUN} --quiet)
set_tests_properties(tooling.simulate_reference PROPERTIES LABELS integration
                     FIXTURES_SETUP swarm_reference_run)
swarm_python_decode_test(tooling.decode_simulator_log_with_python
                         ${SWARM_REFERENCE_RUN}/frames.log
                         FIXTURES_REQUIRED swarm_reference_run)

# tools/swarm_report.py: figures, report numbers, exit codes on fabricated runs.
add_test(NAME tooling.swarm_report
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_SOURCE_DIR}/tests/tooling/report_test.py
                 --tool ${CMAKE_SOURCE_DIR}/tools/swarm_report.py)
set_tests_properties(tooling.swarm_report PROPERTIES LABELS unit)

# tools/swarm_replay.py: the replay page of the reference run used in headless Chromium (seek
# into the gap, drawn positions and links against trace.csv, details, play/pause, broken pages
# must fail), the video through ffprobe. Label browser: run by the default preset (every
# label), not by the sanitizer preset, which builds nothing this test uses.
add_test(NAME tooling.replay
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/replay_test.py
                 --tool ${PROJECT_SOURCE_DIR}/tools/swarm_replay.py
                 --run ${SWARM_REFERENCE_RUN}
                 --scenario ${PROJECT_SOURCE_DIR}/scenarios/paper.toml
                 --decoder $<TARGET_FILE:swarm_decode>
                 --dbc ${PROJECT_SOURCE_DIR}/can_protocol/swarm.dbc
                 --work ${CMAKE_CURRENT_BINARY_DIR}/replay)
set_tests_properties(tooling.replay PROPERTIES LABELS browser TIMEOUT 400
                     FIXTURES_REQUIRED swarm_reference_run)

# Every user-facing program refuses every bad flag value: exit 2, a message, nothing written.
add_test(NAME tooling.cli_flags
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli_flags_test.py
                 --bin-dir ${PROJECT_BINARY_DIR} --scenario ${PROJECT_SOURCE_DIR}/scenarios/v_flight_5.toml)
set_tests_properties(tooling.cli_flags PROPERTIES LABELS integration)

# swarm_sim's outputs: signals end a run at a tick boundary with whole files (exit 130), no
# earlier run survives, the manifest (checked with hashlib), exit 7 on a broken safety bound,
# and swarm_report.py refusing folders that mix runs.
add_test(NAME tooling.run_outputs
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_outputs_test.py
                 --sim $<TARGET_FILE:swarm_sim> --report ${PROJECT_SOURCE_DIR}/tools/swarm_report.py
                 --scenario ${PROJECT_SOURCE_DIR}/scenarios/paper.toml
                 --bound-broken ${CMAKE_CURRENT_SOURCE_DIR}/data/bound_broken.toml
                 --work ${CMAKE_CURRENT_BINARY_DIR}/run_outputs)
set_tests_properties(tooling.run_outputs PROPERTIES LABELS integration TIMEOUT 600)

# The secured layout (issue 12) as canmatrix reads it from the committed DBC.
add_test(NAME tooling.dbc_secured_layout
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/dbc_secured_layout_test.py
                 --dbc ${PROJECT_SOURCE_DIR}/can_protocol/swarm.dbc)
set_tests_properties(tooling.dbc_secured_layout PROPERTIES LABELS unit)

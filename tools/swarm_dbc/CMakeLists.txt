# swarm_dbc: the DBC file and the PROTOCOL.md tables, generated from message_set.hpp.
add_executable(swarm_dbc main.cpp generate.cpp)
target_link_libraries(swarm_dbc PRIVATE can_protocol cli_text CLI11::CLI11)
target_compile_definitions(swarm_dbc PRIVATE SWARM_PROJECT_VERSION="${PROJECT_VERSION}")
swarm_host(swarm_dbc)

# Every build generates ${CMAKE_BINARY_DIR}/swarm.dbc.
set(SWARM_GENERATED_DBC ${CMAKE_BINARY_DIR}/swarm.dbc)
add_custom_command(
  OUTPUT ${SWARM_GENERATED_DBC}
  COMMAND swarm_dbc --output ${SWARM_GENERATED_DBC}
  DEPENDS swarm_dbc
  COMMENT "Generating swarm.dbc from message_set.hpp"
  VERBATIM)
add_custom_target(swarm_dbc_file ALL DEPENDS ${SWARM_GENERATED_DBC})

# The committed artefacts must match the tool's output.
set(_check ${CMAKE_CURRENT_SOURCE_DIR}/check_generated.cmake)
set(_hint "cmake --build ${CMAKE_BINARY_DIR} --target protocol_regenerate")
add_test(NAME protocol.dbc_up_to_date
         COMMAND ${CMAKE_COMMAND} -DMODE=dbc -DFILE=${PROJECT_SOURCE_DIR}/can_protocol/swarm.dbc
                 -DTOOL=$<TARGET_FILE:swarm_dbc> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/check
                 -DHINT=${_hint} -P ${_check})
add_test(NAME protocol.doc_up_to_date
         COMMAND ${CMAKE_COMMAND} -DMODE=doc -DFILE=${PROJECT_SOURCE_DIR}/docs/PROTOCOL.md
                 -DTOOL=$<TARGET_FILE:swarm_dbc> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/check
                 -DHINT=${_hint} -P ${_check})
set_tests_properties(protocol.dbc_up_to_date protocol.doc_up_to_date PROPERTIES LABELS unit)

# Rewrites can_protocol/swarm.dbc and the generated section of docs/PROTOCOL.md in the
# source tree (review and commit the result).
add_custom_target(protocol_regenerate
  COMMAND ${CMAKE_COMMAND} -DMODE=dbc -DUPDATE=ON -DFILE=${PROJECT_SOURCE_DIR}/can_protocol/swarm.dbc
          -DTOOL=$<TARGET_FILE:swarm_dbc> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/check -P ${_check}
  COMMAND ${CMAKE_COMMAND} -DMODE=doc -DUPDATE=ON -DFILE=${PROJECT_SOURCE_DIR}/docs/PROTOCOL.md
          -DTOOL=$<TARGET_FILE:swarm_dbc> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/check -P ${_check}
  DEPENDS swarm_dbc
  COMMENT "Regenerating can_protocol/swarm.dbc and docs/PROTOCOL.md tables"
  VERBATIM)

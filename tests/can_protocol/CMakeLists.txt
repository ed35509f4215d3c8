# tests/can_protocol: the message set, E2E protection and codec.
swarm_gtest(can_protocol_tests unit
  crc_identifier_test.cpp
  message_table_test.cpp
  codec_test.cpp
  field_limits_test.cpp
  decode_reject_test.cpp
  sequence_test.cpp
)
target_link_libraries(can_protocol_tests PRIVATE can_protocol)

# AES-128-CMAC against the standards' vectors and OpenSSL's libcrypto (independent oracle).
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
swarm_gtest(cmac_test unit cmac_test.cpp secured_frame_test.cpp)
target_link_libraries(cmac_test PRIVATE can_protocol OpenSSL::Crypto)

# message_set.hpp promises that target code never touches double: check the cross-compiled
# objects (when the arm-none-eabi toolchain is installed).
find_program(SWARM_ARM_GXX arm-none-eabi-g++)
if(SWARM_ARM_GXX)
  add_test(NAME can_protocol.no_double_on_target
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/no_double -P
                   ${CMAKE_CURRENT_SOURCE_DIR}/check_no_double.cmake)
  set_tests_properties(can_protocol.no_double_on_target PROPERTIES LABELS unit)
endif()

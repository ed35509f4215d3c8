# The fuzz harnesses, a project of its own: libFuzzer needs clang, the main build uses g++.
# tests/fuzz/CMakeLists.txt builds it (ExternalProject) with SWARM_ROOT = the source tree.
cmake_minimum_required(VERSION 3.25)
project(swarm_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
find_package(nlohmann_json REQUIRED)

set(flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
          -g -O1 -Wall -Wextra -Werror)
add_executable(candump_fuzz
  candump_fuzz.cpp
  ${SWARM_ROOT}/tools/candump_format.cpp
  ${SWARM_ROOT}/tools/swarm_decode/decode_output.cpp
  ${SWARM_ROOT}/tools/swarm_decode/log_decoder.cpp
  ${SWARM_ROOT}/tools/swarm_decode/mac_verifier.cpp
  ${SWARM_ROOT}/can_protocol/src/messages.cpp
  ${SWARM_ROOT}/can_protocol/src/signal_codec.cpp
  ${SWARM_ROOT}/can_protocol/src/aes128.cpp
  ${SWARM_ROOT}/can_protocol/src/cmac.cpp
  ${SWARM_ROOT}/can_protocol/src/secured_frame.cpp)
target_include_directories(candump_fuzz PRIVATE ${SWARM_ROOT}/tools ${SWARM_ROOT}/tools/swarm_decode
                                                ${SWARM_ROOT}/can_protocol/include)
target_compile_options(candump_fuzz PRIVATE ${flags})
target_link_options(candump_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(candump_fuzz PRIVATE nlohmann_json::nlohmann_json)

# fw::FrameSecurity::open() and the freshness rebuild (issue 12).
add_executable(frame_security_fuzz
  frame_security_fuzz.cpp
  ${SWARM_ROOT}/firmware/src/frame_security.cpp
  ${SWARM_ROOT}/can_protocol/src/messages.cpp
  ${SWARM_ROOT}/can_protocol/src/signal_codec.cpp
  ${SWARM_ROOT}/can_protocol/src/aes128.cpp
  ${SWARM_ROOT}/can_protocol/src/cmac.cpp
  ${SWARM_ROOT}/can_protocol/src/secured_frame.cpp)
target_include_directories(frame_security_fuzz PRIVATE ${SWARM_ROOT}/firmware/include
                                                       ${SWARM_ROOT}/can_protocol/include)
target_compile_definitions(frame_security_fuzz PRIVATE SWARM_MAX_AGENTS=64)
target_compile_options(frame_security_fuzz PRIVATE ${flags})
target_link_options(frame_security_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

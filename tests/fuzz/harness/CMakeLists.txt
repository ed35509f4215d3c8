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

# The scenario reader (sim::parse_scenario) and what an accepted file leads to: the agents'
# configurations and a few simulated ticks. The whole in-process simulator is compiled here
# with the fuzzing flags (globs, so the harness follows the libraries' file lists).
find_package(tomlplusplus REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
file(GLOB scenario_fuzz_firmware CONFIGURE_DEPENDS ${SWARM_ROOT}/firmware/src/*.cpp
     ${SWARM_ROOT}/can_protocol/src/*.cpp ${SWARM_ROOT}/hal/src/*.cpp
     ${SWARM_ROOT}/hal/sim/src/*.cpp)
file(GLOB scenario_fuzz_sim CONFIGURE_DEPENDS ${SWARM_ROOT}/sim_host/src/*.cpp)
# Not the in-process simulator: run identity and outputs, live and hosted modes, PIL.
list(FILTER scenario_fuzz_sim EXCLUDE REGEX
     "/(run|run_outputs|run_recorder|mission_metrics|interrupt|plant_link|hosted_node|lockstep|socketcan_link|live_run|pil)\\.cpp$")
add_executable(scenario_fuzz scenario_fuzz.cpp ${scenario_fuzz_firmware} ${scenario_fuzz_sim}
               ${SWARM_ROOT}/tools/candump_format.cpp)
target_include_directories(scenario_fuzz PRIVATE ${SWARM_ROOT}/firmware/include
  ${SWARM_ROOT}/can_protocol/include ${SWARM_ROOT}/hal/include ${SWARM_ROOT}/hal/sim/include
  ${SWARM_ROOT}/sim_host/include ${SWARM_ROOT}/sim_host/src ${SWARM_ROOT}/tools)
target_compile_definitions(scenario_fuzz PRIVATE SWARM_MAX_AGENTS=64)
target_compile_options(scenario_fuzz PRIVATE ${flags})
target_link_options(scenario_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(scenario_fuzz PRIVATE tomlplusplus::tomlplusplus OpenSSL::Crypto
                      Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)

# candump_format: the `candump -L` line format (tools/candump_format.hpp), a host library
# for the tools here and for the simulator's log writer.
add_library(candump_format STATIC ${CMAKE_CURRENT_SOURCE_DIR}/../candump_format.cpp)
target_include_directories(candump_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(candump_format PUBLIC can_protocol cli_text)
swarm_host(candump_format)

# swarm_decode: human-readable or JSON decoding of candump logs.
add_library(swarm_decode_output STATIC decode_output.cpp log_decoder.cpp mac_verifier.cpp)
target_include_directories(swarm_decode_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(swarm_decode_output PUBLIC candump_format can_protocol
                                                 nlohmann_json::nlohmann_json)
swarm_host(swarm_decode_output)

add_executable(swarm_decode main.cpp)
target_link_libraries(swarm_decode PRIVATE swarm_decode_output cli_text CLI11::CLI11)
swarm_host(swarm_decode)

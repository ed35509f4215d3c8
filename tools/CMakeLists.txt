# Host-side command-line tools.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

# Header-only helpers of every user-facing program: escaping untrusted text for messages
# (text_escape.hpp) and the flag checks CLI11 lacks (cli_flags.hpp).
add_library(cli_text INTERFACE)
target_include_directories(cli_text INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
add_subdirectory(swarm_dbc)
add_subdirectory(swarm_decode)
add_subdirectory(bus_load)

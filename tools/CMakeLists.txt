# Host-side command-line tools.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
add_subdirectory(swarm_dbc)
add_subdirectory(swarm_decode)

# swarm_bus_load: the bus cost of the secured frames, exact stuffed bits (docs/PROTOCOL.md).
# The CAN FD bit counter is the simulated bus's (sim_host/src/fd_frame_bits.cpp).
add_executable(swarm_bus_load main.cpp)
target_link_libraries(swarm_bus_load PRIVATE sim_host firmware can_protocol CLI11::CLI11)
swarm_host(swarm_bus_load)

add_test(NAME protocol.bus_cost_up_to_date
         COMMAND swarm_bus_load --check ${PROJECT_SOURCE_DIR}/docs/PROTOCOL.md)
set_tests_properties(protocol.bus_cost_up_to_date PROPERTIES LABELS unit)

# Linux backend (host only, excluded from the freestanding lint): SocketCAN port, monotonic
# clock and the SYNC-driven lockstep clock. Used by swarm_sim (mirror and hosted-nodes modes)
# and swarm_node.
add_library(hal_linux STATIC src/linux_can_port.cpp src/clocks.cpp)
target_include_directories(hal_linux PUBLIC include)
target_link_libraries(hal_linux PUBLIC hal can_protocol)
swarm_host(hal_linux)

# Hardware abstraction: interfaces in include/hal, one folder per backend.
add_library(hal STATIC src/interfaces.cpp)
target_include_directories(hal PUBLIC include)
target_link_libraries(hal PUBLIC can_protocol)
swarm_freestanding(hal)

# Simulator backend: fixed-capacity mailboxes the host fills between steps. Allocation-free
# (send/receive run inside firmware steps), so it also builds for the target, where the
# processor-in-the-loop replay (pil/) uses its mailboxes.
add_library(hal_sim STATIC sim/src/sim_can_port.cpp)
target_include_directories(hal_sim PUBLIC sim/include)
target_link_libraries(hal_sim PUBLIC hal)
swarm_freestanding(hal_sim)

# Cortex-M backend (start-up, vector table, SysTick clock, semihosting; the images that link it
# are in images/).
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "^cortex-m")
  add_subdirectory(cortex_m)
endif()

# Linux backend (SocketCAN port, clocks; hal/linux/CMakeLists.txt): host builds on Linux only.
if(NOT SWARM_FIRMWARE_ONLY AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(linux)
endif()

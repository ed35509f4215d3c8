cmake_minimum_required(VERSION 3.25)
project(swarm_dfrpsr VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The one place the compile-time capacities are chosen (see firmware/include/firmware/capacities.hpp).
set(SWARM_MAX_AGENTS 64 CACHE STRING "Largest swarm the firmware is built for (2..127)")

if(CMAKE_CROSSCOMPILING)
  set(SWARM_FIRMWARE_ONLY_DEFAULT ON)
else()
  set(SWARM_FIRMWARE_ONLY_DEFAULT OFF)
endif()
option(SWARM_FIRMWARE_ONLY "Build only the freestanding libraries (firmware, hal interfaces, can_protocol, pil)"
       ${SWARM_FIRMWARE_ONLY_DEFAULT})
option(SWARM_SANITIZE "Build host code with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SwarmFlags)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(can_protocol)
add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(pil)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "^cortex-m")
  add_subdirectory(images)
endif()

if(NOT SWARM_FIRMWARE_ONLY)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(sim_host)
  add_subdirectory(tools)
  add_subdirectory(bench)
  add_subdirectory(tests)
endif()

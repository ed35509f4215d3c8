# The agent controller: fixed-step, allocation-free, behind the HAL.
add_library(firmware STATIC
  src/agent_controller.cpp
  src/link.cpp
  src/swarm_state.cpp
  src/leader_planner.cpp
  src/gap_passage.cpp
  src/follower_planner.cpp
  src/broadcast.cpp
  src/fix_filter.cpp
  src/avoidance.cpp
  src/navigation.cpp
  src/neighbour_table.cpp
  src/obstacle_detection.cpp
  src/gap_width.cpp
  src/registration.cpp
  src/safe_velocity.cpp
  src/safety_filter.cpp
  src/held_vehicles.cpp
  src/frame_security.cpp
)
target_include_directories(firmware PUBLIC include)
target_link_libraries(firmware PUBLIC hal can_protocol Eigen3::Eigen)
target_compile_definitions(firmware PUBLIC SWARM_MAX_AGENTS=${SWARM_MAX_AGENTS})
swarm_freestanding(firmware)

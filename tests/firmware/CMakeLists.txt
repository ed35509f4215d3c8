swarm_gtest(firmware_test unit
  fmath_test.cpp
  formation_test.cpp
  rate_group_test.cpp
  neighbour_table_test.cpp
  membership_test.cpp
  swarm_state_test.cpp
  obstacle_detection_test.cpp
  navigation_test.cpp
  agent_controller_test.cpp
  queue_test.cpp
  avoidance_test.cpp
  avoidance_reference_test.cpp
  safe_velocity_test.cpp
  fix_filter_test.cpp
  registration_test.cpp
  safety_filter_test.cpp
)
target_link_libraries(firmware_test PRIVATE firmware hal_sim sim_host)

# Processor-in-the-loop (docs/MCU.md): the AgentConfig serialisation and the tick record with
# its byte codec (both also the hosted nodes': sim_host links this), the replay HAL and the
# TickRunner that feed one record to a controller, the trace format, and the trace replay
# loop shared by the host test and the Cortex-M image.
# Freestanding, built for host and target; it sits above the firmware (the runner drives an
# AgentController), so the HAL below never sees the firmware.
add_library(pil STATIC src/agent_config_codec.cpp src/tick_record.cpp
  src/trace_format.cpp src/replay_hal.cpp src/tick_runner.cpp src/pil_runner.cpp
  src/sim_hal_record.cpp)
target_include_directories(pil PUBLIC include)
target_link_libraries(pil PUBLIC hal_sim firmware)
swarm_freestanding(pil)

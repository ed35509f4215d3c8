# Processor-in-the-loop (docs/MCU.md): the AgentConfig serialisation (also the hosted nodes'
# configuration check), the trace format, the replay HAL that feeds one recorded
# tick to a controller, and the runner shared by the host test and the Cortex-M image.
# Freestanding, built for host and target; it sits above the firmware (the runner drives an
# AgentController), so the HAL below never sees the firmware.
add_library(pil STATIC src/agent_config_codec.cpp src/trace_format.cpp src/replay_hal.cpp src/pil_runner.cpp)
target_include_directories(pil PUBLIC include)
target_link_libraries(pil PUBLIC hal_sim firmware)
swarm_freestanding(pil)

# Swarm messages on classic CAN: the message set (source of truth), E2E protection, codec.
add_library(can_protocol STATIC src/signal_codec.cpp src/messages.cpp src/aes128.cpp src/cmac.cpp
                               src/secured_frame.cpp)
target_include_directories(can_protocol PUBLIC include)
swarm_freestanding(can_protocol)

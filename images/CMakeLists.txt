# Firmware images for Cortex-M boards (cross builds only; the board's start-up, linker script
# and clock come from hal/cortex_m):
#
#   swarm_fw_pil              the processor-in-the-loop image (swarm_fw_pil.cpp), .elf
#   swarm_registration_meter  instructions per work unit of the Turn-Back registration, per
#                             piece of work (swarm_registration_meter.cpp), .elf
#   swarm_heap_canary         a deliberately heap-using image (tests/mcu), on request only

# Links an image for the board, with a map file and a cross-reference table for the no-heap
# test (tests/mcu/check_elf_no_heap.py).
function(swarm_mcu_image target)
  get_target_property(script hal_cortex_m_startup SWARM_LINKER_SCRIPT)
  set_target_properties(${target} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${script})
  target_link_libraries(${target} PRIVATE hal_cortex_m_startup hal_cortex_m)
  target_link_options(${target} PRIVATE
    -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map -Wl,--cref)
  swarm_freestanding(${target})
endfunction()

add_executable(swarm_fw_pil swarm_fw_pil.cpp)
target_link_libraries(swarm_fw_pil PRIVATE pil swarm_key_slot)
swarm_mcu_image(swarm_fw_pil)

add_executable(swarm_registration_meter swarm_registration_meter.cpp)
target_link_libraries(swarm_registration_meter PRIVATE firmware)
swarm_mcu_image(swarm_registration_meter)

# The no-heap check's proof that it catches an allocation (tests/mcu, mcu.no_heap_elf_catches).
# Not a product; built only on request.
add_executable(swarm_heap_canary EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/tests/mcu/heap_canary.cpp)
swarm_mcu_image(swarm_heap_canary)

# The swarm key slot (key_slot.cpp, docs/MCU.md "Key slot"): linked by the image whose link
# stage seals frames; provisioned after the link by tools/provision_key.py.
add_library(swarm_key_slot STATIC key_slot.cpp)
target_include_directories(swarm_key_slot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(swarm_key_slot PUBLIC can_protocol)
swarm_freestanding(swarm_key_slot)

add_executable(swarm_frame_meter swarm_frame_meter.cpp)
target_link_libraries(swarm_frame_meter PRIVATE firmware)
swarm_mcu_image(swarm_frame_meter)

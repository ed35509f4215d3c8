# Cortex-M backend and images (cross builds only; see cmake/arm-none-eabi-*.cmake).
#
#   hal_cortex_m          SysTick tick clock, semihosting (library)
#   hal_cortex_m_startup  Reset_Handler, vector table, default handlers (object library: every
#                         image links all of it, the vector table above all)
#   swarm_fw_pil          the processor-in-the-loop image (app/swarm_fw_pil.cpp), .elf
#   swarm_registration_meter  instructions per work unit of the Turn-Back registration, per
#                         piece of work (app/swarm_registration_meter.cpp), .elf
#
# The board decides the linker script and the processor clock the SysTick meter runs on.
set(SWARM_MCU_BOARD "mps2-an386" CACHE STRING "Board the Cortex-M images are linked for")
set_property(CACHE SWARM_MCU_BOARD PROPERTY STRINGS mps2-an386 mps2-an500)
if(SWARM_MCU_BOARD STREQUAL "mps2-an386" OR SWARM_MCU_BOARD STREQUAL "mps2-an500")
  # QEMU's MPS2 models clock the core (and SysTick on the processor clock) at 25 MHz.
  set(SWARM_MCU_CORE_HZ 25000000)
  set(SWARM_MCU_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/ld/mps2_an386.ld)
else()
  message(FATAL_ERROR "SWARM_MCU_BOARD: unknown board '${SWARM_MCU_BOARD}'")
endif()

add_library(hal_cortex_m STATIC src/systick_clock.cpp src/semihosting.cpp)
target_include_directories(hal_cortex_m PUBLIC include)
target_link_libraries(hal_cortex_m PUBLIC hal)
swarm_freestanding(hal_cortex_m)

add_library(hal_cortex_m_startup OBJECT src/startup.cpp)
target_link_libraries(hal_cortex_m_startup PUBLIC hal_cortex_m)
swarm_freestanding(hal_cortex_m_startup)

# Links an image: our start-up instead of crt0 (-nostartfiles), newlib-nano for memcpy and
# friends, nosys stubs so that an accidental malloc still links and the no-heap test
# (tests/mcu) can name what pulled it in; a map file with a cross-reference table for it.
function(swarm_mcu_image target)
  set_target_properties(${target} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${SWARM_MCU_LINKER_SCRIPT})
  target_link_libraries(${target} PRIVATE hal_cortex_m_startup hal_cortex_m)
  target_link_options(${target} PRIVATE
    -T${SWARM_MCU_LINKER_SCRIPT} -nostartfiles --specs=nano.specs --specs=nosys.specs
    -Wl,--gc-sections -Wl,--no-warn-rwx-segments
    -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map -Wl,--cref)
  swarm_freestanding(${target})
endfunction()

add_executable(swarm_fw_pil app/swarm_fw_pil.cpp)
target_link_libraries(swarm_fw_pil PRIVATE hal_replay)
target_compile_definitions(swarm_fw_pil PRIVATE SWARM_MCU_CORE_HZ=${SWARM_MCU_CORE_HZ})
swarm_mcu_image(swarm_fw_pil)

add_executable(swarm_registration_meter app/swarm_registration_meter.cpp)
target_link_libraries(swarm_registration_meter PRIVATE firmware)
target_compile_definitions(swarm_registration_meter PRIVATE SWARM_MCU_CORE_HZ=${SWARM_MCU_CORE_HZ})
swarm_mcu_image(swarm_registration_meter)

# A deliberately heap-using image: the no-heap check's proof that it catches an allocation
# (tests/mcu, mcu.no_heap_elf_catches). Not a product; built only on request.
add_executable(swarm_heap_canary EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/tests/mcu/heap_canary.cpp)
swarm_mcu_image(swarm_heap_canary)

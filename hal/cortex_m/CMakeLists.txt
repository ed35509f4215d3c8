# Cortex-M backend (cross builds only; see cmake/arm-none-eabi-*.cmake). The images that link
# it are in images/.
#
#   hal_cortex_m          SysTick tick clock, semihosting (library)
#   hal_cortex_m_startup  Reset_Handler, vector table, default handlers (object library: every
#                         image links all of it, the vector table above all)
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

# What every image for this board links with (images/CMakeLists.txt, swarm_mcu_image()): our
# start-up instead of crt0 (-nostartfiles), newlib-nano for memcpy and friends, nosys stubs so
# that an accidental malloc still links and the no-heap test (tests/mcu) can name what pulled it
# in, the board's linker script; and the processor clock the SysTick meter runs on.
target_link_options(hal_cortex_m_startup INTERFACE
  -T${SWARM_MCU_LINKER_SCRIPT} -nostartfiles --specs=nano.specs --specs=nosys.specs
  -Wl,--gc-sections -Wl,--no-warn-rwx-segments)
set_target_properties(hal_cortex_m_startup PROPERTIES SWARM_LINKER_SCRIPT ${SWARM_MCU_LINKER_SCRIPT})
target_compile_definitions(hal_cortex_m INTERFACE SWARM_MCU_CORE_HZ=${SWARM_MCU_CORE_HZ})

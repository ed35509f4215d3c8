# Cross toolchain: Cortex-M4F (e.g. QEMU mps2-an386), hard float, newlib.
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)
set(SWARM_MCU_CPU_FLAGS "-mcpu=cortex-m4 -mfloat-abi=hard -mfpu=fpv4-sp-d16")
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)

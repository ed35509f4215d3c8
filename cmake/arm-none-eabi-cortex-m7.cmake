# Cross toolchain: Cortex-M7 (e.g. QEMU mps2-an500), hard float, newlib. The M7's FPv5 unit
# (single and double precision): the firmware's float code compiles to the same IEEE
# operations; doubles, which it does not use, would be hardware too.
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)
set(SWARM_MCU_CPU_FLAGS "-mcpu=cortex-m7 -mfloat-abi=hard -mfpu=fpv5-d16")
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)

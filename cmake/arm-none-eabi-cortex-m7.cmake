# Cross toolchain: Cortex-M7 (e.g. QEMU mps2-an500), hard float, newlib. As the Cortex-M4F file,
# with the M7's FPv5 unit (single and double precision: the firmware's float code compiles to
# the same IEEE operations; doubles, which it does not use, would be hardware too).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(SWARM_MCU_FLAGS "-mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-d16 -ffunction-sections -fdata-sections")
set(CMAKE_C_FLAGS_INIT "${SWARM_MCU_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${SWARM_MCU_FLAGS}")

# Eigen is header-only and lives in the host's /usr/include: let find_package see it,
# but never link host libraries.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

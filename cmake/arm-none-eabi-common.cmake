# What every arm-none-eabi toolchain file of this project shares. The including file sets
# CMAKE_SYSTEM_PROCESSOR and SWARM_MCU_CPU_FLAGS (core and FPU) first.
set(CMAKE_SYSTEM_NAME Generic)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(SWARM_MCU_FLAGS "${SWARM_MCU_CPU_FLAGS} -mthumb -ffunction-sections -fdata-sections")
set(CMAKE_C_FLAGS_INIT "${SWARM_MCU_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${SWARM_MCU_FLAGS}")

# Eigen is header-only and lives in the host's /usr/include: let find_package see it,
# but never link host libraries.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# The codec must not do double-precision arithmetic on the target (Cortex-M4F has a
# single-precision FPU only: every double operation would be a soft-float library call).
# Compiles the can_protocol sources with the cross toolchain and fails if the objects call
# any __aeabi_d* helper.
#   cmake -DSOURCE_DIR=<repo> -DWORK_DIR=<dir> -P check_no_double.cmake
cmake_minimum_required(VERSION 3.25)
include(${SOURCE_DIR}/cmake/arm-none-eabi-cortex-m4f.cmake)  # CMAKE_CXX_COMPILER, SWARM_MCU_FLAGS
find_program(CXX ${CMAKE_CXX_COMPILER} REQUIRED)
find_program(NM arm-none-eabi-nm REQUIRED)
separate_arguments(mcu_flags UNIX_COMMAND "${SWARM_MCU_FLAGS}")
file(MAKE_DIRECTORY ${WORK_DIR})
set(failed "")
foreach(src signal_codec messages)
  set(obj ${WORK_DIR}/${src}.o)
  execute_process(
    COMMAND ${CXX} ${mcu_flags} -std=c++20 -O2 -fno-exceptions -fno-rtti -ffp-contract=off
            -I${SOURCE_DIR}/can_protocol/include -c ${SOURCE_DIR}/can_protocol/src/${src}.cpp
            -o ${obj}
    RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "cross-compiling ${src}.cpp failed")
  endif()
  execute_process(COMMAND ${NM} -u ${obj} OUTPUT_VARIABLE undefined)
  string(REGEX MATCHALL "__aeabi_[a-z0-9]*d[a-z0-9]*" calls "${undefined}")
  # __aeabi_d* (double ops) and __aeabi_*2d / f2d conversions; __aeabi_idiv etc. are integer.
  list(FILTER calls INCLUDE REGEX "__aeabi_(d[a-z0-9]+|[a-z0-9]+2d)$")
  if(calls)
    list(REMOVE_DUPLICATES calls)
    string(APPEND failed "  ${src}.cpp: ${calls}\n")
  endif()
endforeach()
if(failed)
  message(FATAL_ERROR "double-precision helpers called on the target:\n${failed}")
endif()
message(STATUS "no double-precision arithmetic in can_protocol on the target")

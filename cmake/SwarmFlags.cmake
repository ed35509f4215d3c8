# Compiler flags shared by every target, and the stricter set for freestanding code.

# Bit-identical float results between host and target need the same operation order:
# no fused multiply-add contraction anywhere.
add_compile_options(-ffp-contract=off)

if(SWARM_SANITIZE)
  # -fno-sanitize=vptr: UBSan's vptr check needs the type information of every polymorphic
  # class it sees called, and the freestanding classes (HAL ports, built with -fno-rtti) have
  # none: hosted code calling them would not link.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

set(SWARM_HOST_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Werror)

# Firmware-side code (firmware/, hal interfaces, can_protocol/) must build for a
# microcontroller: no exceptions, no RTTI, no heap inside Eigen, warnings as errors.
function(swarm_freestanding target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wdouble-promotion
    -Wnon-virtual-dtor -Werror
    $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>
    # No errno from math: otherwise every sqrt keeps a call to libm's sqrtf for the error
    # case, and the image links libm (fm::sqrt never takes that path; results are the same).
    -fno-math-errno)
  target_compile_definitions(${target} PUBLIC EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE)
endfunction()

function(swarm_host target)
  target_compile_options(${target} PRIVATE ${SWARM_HOST_WARNINGS})
endfunction()

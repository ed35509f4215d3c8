# Compiler flags shared by every target, and the stricter set for freestanding code.

# Bit-identical float results between host and target need the same operation order:
# no fused multiply-add contraction anywhere.
add_compile_options(-ffp-contract=off)

if(SWARM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

set(SWARM_HOST_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Werror)

# Firmware-side code (firmware/, hal interfaces, can_protocol/) must build for a
# microcontroller: no exceptions, no RTTI, no heap inside Eigen, warnings as errors.
function(swarm_freestanding target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wdouble-promotion
    -Wnon-virtual-dtor -Werror
    $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>)
  target_compile_definitions(${target} PUBLIC EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE)
endfunction()

function(swarm_host target)
  target_compile_options(${target} PRIVATE ${SWARM_HOST_WARNINGS})
endfunction()

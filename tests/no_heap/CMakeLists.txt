# Heap-allocation counting for host tests: alloc_counter replaces the global allocation
# functions (see alloc_counter.hpp), and swarm_no_heap_test() builds a GoogleTest binary with
# it, to prove that code such as a firmware step allocates nothing.
#
#   swarm_no_heap_test(firmware_no_heap_test firmware_no_heap_test.cpp)
#   target_link_libraries(firmware_no_heap_test PRIVATE sim_host)
#
# The function exists from this file on: call it here in tests/no_heap/ (or in a directory
# added after it). Under SWARM_SANITIZE it registers nothing, because AddressSanitizer
# replaces malloc itself and the two cannot share a binary.

if(SWARM_SANITIZE)
  message(STATUS "tests/no_heap: skipped (SWARM_SANITIZE: AddressSanitizer owns malloc)")
  function(swarm_no_heap_test name)
  endfunction()
  return()
endif()

add_library(alloc_counter STATIC alloc_counter.cpp)
target_include_directories(alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
swarm_host(alloc_counter)

# A GoogleTest binary, every case labelled unit, with the counting allocator linked in whole:
# the replacement functions must be in the executable for them to take over from glibc's.
function(swarm_no_heap_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,alloc_counter>"
                                        GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  swarm_host(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

swarm_no_heap_test(alloc_counter_test alloc_counter_test.cpp)
find_package(Threads REQUIRED)
target_link_libraries(alloc_counter_test PRIVATE Threads::Threads)

# The firmware allocates nothing while it steps, over whole scenarios.
swarm_no_heap_test(firmware_no_heap_test firmware_no_heap_test.cpp)
target_link_libraries(firmware_no_heap_test PRIVATE sim_host)
target_compile_definitions(firmware_no_heap_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The mission metrics' memory does not grow with the run's length.
swarm_no_heap_test(metrics_memory_test metrics_memory_test.cpp)
target_link_libraries(metrics_memory_test PRIVATE sim_host)
target_compile_definitions(metrics_memory_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The host simulator's tick loop allocates nothing in steady state, on one or two threads
# (bounds in tests/data/perf_counts.json).
swarm_no_heap_test(host_tick_alloc_test host_tick_alloc_test.cpp)
target_link_libraries(host_tick_alloc_test PRIVATE sim_host)
target_compile_definitions(host_tick_alloc_test PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out")

# Fuzz tests (docs/FUZZING.md): libFuzzer harnesses built with clang (Debian's clang and
# libclang-rt-14-dev, installed by tools/setup.sh) as a project of their own, and run here as
# CTest tests for a fixed number of executions from the committed seed corpus (seconds);
# long runs by hand (docs/FUZZING.md). Not in the sanitizer build: the harnesses carry
# AddressSanitizer and UndefinedBehaviorSanitizer themselves.
if(SWARM_SANITIZE)
  return()
endif()
find_program(SWARM_CLANGXX NAMES clang++-14 clang++)
if(NOT SWARM_CLANGXX)
  message(FATAL_ERROR "clang++ not found: bash tools/setup.sh installs clang and "
                      "libclang-rt-14-dev (libFuzzer)")
endif()
include(ExternalProject)
set(fuzz_bin ${CMAKE_CURRENT_BINARY_DIR}/harness)
ExternalProject_Add(swarm_fuzzers
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/harness
  BINARY_DIR ${fuzz_bin}
  CMAKE_ARGS -DCMAKE_CXX_COMPILER=${SWARM_CLANGXX} -DSWARM_ROOT=${PROJECT_SOURCE_DIR}
             -DCMAKE_BUILD_TYPE=RelWithDebInfo
  CMAKE_CACHE_ARGS -DCMAKE_CXX_COMPILER_LAUNCHER:STRING=${CMAKE_CXX_COMPILER_LAUNCHER}
  BUILD_ALWAYS ON
  INSTALL_COMMAND ""
  BUILD_BYPRODUCTS ${fuzz_bin}/candump_fuzz ${fuzz_bin}/frame_security_fuzz ${fuzz_bin}/scenario_fuzz)

# A fixed number of executions with a fixed seed: the same inputs every run (about 12 s on
# these machines, 2500 executions a second under AddressSanitizer and UBSan).
set(SWARM_FUZZ_RUNS 30000)
# The scenario harness builds and steps a simulator per accepted input: about 1000 a second.
set(SWARM_FUZZ_SCENARIO_RUNS 10000)
add_test(NAME fuzz.candump_lines
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${fuzz_bin}/candump_fuzz
                 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/candump ${CMAKE_CURRENT_BINARY_DIR}/candump
                 -runs=${SWARM_FUZZ_RUNS} -seed=1)
set_tests_properties(fuzz.candump_lines PROPERTIES LABELS "integration;fuzz" TIMEOUT 300)

# fw::FrameSecurity::open() (issue 12): genuine frames always accepted, nothing without the key.
add_test(NAME fuzz.frame_security
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${fuzz_bin}/frame_security_fuzz
                 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/frame_security
                 ${CMAKE_CURRENT_BINARY_DIR}/frame_security -runs=${SWARM_FUZZ_RUNS} -seed=1)
set_tests_properties(fuzz.frame_security PROPERTIES LABELS "integration;fuzz" TIMEOUT 300)

# The scenario reader (sim::parse_scenario) and the simulator an accepted file builds: seeded
# from the shipped scenarios themselves (read only), so every table and key starts covered.
add_test(NAME fuzz.scenario_files
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${fuzz_bin}/scenario_fuzz
                 ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/scenario
                 -runs=${SWARM_FUZZ_SCENARIO_RUNS} -seed=1)
set_tests_properties(fuzz.scenario_files PROPERTIES LABELS "integration;fuzz" TIMEOUT 300)

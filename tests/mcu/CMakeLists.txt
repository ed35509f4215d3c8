# The firmware on a microcontroller (docs/MCU.md), CTest label mcu:
#
#   mcu.PilReplay.* / TraceFormat.*   host: a trace replayed through a fresh controller
#                                     reproduces the simulation bit for bit (no QEMU)
#   mcu.pil_leader, mcu.pil_follower  the Cortex-M4F image under qemu-system-arm -M mps2-an386
#                                     replays the traces; outputs identical bit for bit
#   mcu.pil_cortex_m7                 the same with the Cortex-M7 image on mps2-an500
#   mcu.no_heap_elf                   the linked image contains no allocator; the _catches
#                                     variant proves the check finds one in a canary image
#   mcu.image_fits                    flash and RAM of the image against the reference part
#   mcu.step_budget, _max             worst instructions per step, N = 5 and N = maximum
#   mcu.registration_work_meter       instructions per work unit of each piece of the Turn-Back
#                                     registration, and per control step's share
#
# The images are cross-built from this (host) build tree with the arm-none-eabi toolchain
# file, as an external project: `cmake --build BUILD` builds them, ctest -L mcu runs the tests.

# The reference scenario and the agents whose runs are compared: switch scenarios here.
set(SWARM_MCU_SCENARIO "${PROJECT_SOURCE_DIR}/scenarios/paper.toml"
    CACHE FILEPATH "Reference scenario of the processor-in-the-loop and step-budget tests")
set(SWARM_MCU_LEADER 1 CACHE STRING "Agent ID of the leader's PIL run")
set(SWARM_MCU_FOLLOWER 4 CACHE STRING "Agent ID of the follower's PIL run")
# The modes every compared agent must go through (its AgentMotion broadcasts), in order: the
# PIL runs must cover the whole reshaping and Turn-Back, not just formation flight. Empty for
# scenarios without obstacles (v_flight_*.toml).
set(SWARM_MCU_REQUIRE_MODES "formation,reshape,turn_back,formation"
    CACHE STRING "Modes the PIL runs must cover, in order (empty: no requirement)")
set(SWARM_MCU_BUDGET_AGENTS "1 2 3 4 5" CACHE STRING "Agents metered at the scenario's size")
# The step budget is stated at the firmware's maximum swarm size: the leader's Turn-Back
# registration is metered in work units per step (AgentConfig::registration_work_per_step), so
# its share of a step does not grow with the swarm (docs/MCU.md).
set(SWARM_MCU_BUDGET_MAX_AGENTS ${SWARM_MAX_AGENTS}
    CACHE STRING "Swarm size of the step-budget run at the stated maximum")
# The budget: a share of the control period on the reference part, at an assumed CPI
# (docs/MCU.md explains the choice).
set(SWARM_MCU_BUDGET_CORE_HZ 168e6 CACHE STRING "Clock of the reference Cortex-M4 (STM32F405/407)")
set(SWARM_MCU_BUDGET_CPI 1.5 CACHE STRING "Assumed cycles per instruction on the reference part")
set(SWARM_MCU_BUDGET_FRACTION 0.2 CACHE STRING "Share of the control period a step may use")
# Issue 13's target, stated per agent in the reports as met or not (not a failure).
set(SWARM_MCU_BUDGET_TARGET 0.1 CACHE STRING "Share of the control period the reports test against")
# Regression bounds are plain variables, not cache entries, so that a bound changed here reaches
# every build tree, including one configured before the change (a cache entry keeps its first
# value). The worst step of every metered agent, the measured worst plus 3 %
# (docs/MCU.md "Step budget"; measured at 75f8fbf: 150 240 at N = 5 and 173 000 at N = 64, both
# the leader): a change that makes a step heavier fails here, long before it reaches the
# budget. Both are under the 10 % target, 224 000 instructions at CPI 1.5.
# Largest instructions of any step, reference scenario (N = 5).
set(SWARM_MCU_STEP_MAX_INSTRUCTIONS 154800)
# Largest instructions of any step, reference scenario at the maximum N.
set(SWARM_MCU_STEP_MAX_INSTRUCTIONS_AT_MAX 178300)
# The same with the swarm key (issue 12: every frame sealed and opened, AES-128-CMAC; the
# reference scenario flown with scenarios/keys/test_swarm.key, the image's key slot
# provisioned with it): measured at 75f8fbf 153 240 (N = 5) and 163 800 (N = 64), both the
# leader; each that plus 3 % (below the 10 % target, 224 000 instructions at CPI 1.5)
# (docs/MCU.md "Keyed frames").
# Largest instructions of any step, reference scenario keyed (N = 5).
set(SWARM_MCU_STEP_MAX_INSTRUCTIONS_KEYED 157900)
# Largest instructions of any step, reference scenario keyed at the maximum N.
set(SWARM_MCU_STEP_MAX_INSTRUCTIONS_KEYED_AT_MAX 168800)
# A keyed frame's seal or open on the M4F (tests/mcu/frame_meter.py, images/swarm_frame_meter):
# measured at cbd9a26 951 (seal), 791 (open), 775 (a rejected open); the bound is the largest
# plus 3 %.
# Largest instructions of one keyed frame's seal or open on the Cortex-M4F.
set(SWARM_MCU_FRAME_MAX_INSTRUCTIONS 980)
# The registration's cost model on the M4F (docs/MCU.md): no piece of work may cost more than
# this many instructions per work unit, and no control step's share more than this many
# instructions (measured at h/fast: at most 135 920 for 63 points, in 11 000-unit shares; the
# bound is that plus 3 %).
# Largest instructions per registration work unit, any stage.
set(SWARM_MCU_WORK_UNIT_MAX_INSTRUCTIONS 16)
# Largest instructions of one control step's registration share.
set(SWARM_MCU_REGISTRATION_STEP_MAX_INSTRUCTIONS 140000)
# The reference part's memories (STM32F405/407: 1 MiB flash, 128 KiB SRAM plus 64 KiB CCM).
set(SWARM_MCU_PART_FLASH 1048576 CACHE STRING "Flash of the reference part, bytes")
set(SWARM_MCU_PART_RAM 131072 CACHE STRING "Main SRAM of the reference part, bytes")
set(SWARM_MCU_BUILD_TYPE MinSizeRel CACHE STRING "Build type of the Cortex-M images")
option(SWARM_MCU_CORTEX_M7 "Also build the Cortex-M7 image and run its PIL test (mps2-an500)" ON)

# --- host replay (no QEMU) -------------------------------------------------------------------
add_executable(pil_replay_test pil_replay_test.cpp)
target_link_libraries(pil_replay_test PRIVATE sim_host_pil GTest::gtest_main)
target_compile_definitions(pil_replay_test PRIVATE
  SWARM_MCU_SCENARIO="${SWARM_MCU_SCENARIO}"
  SWARM_MCU_CHAINED_SCENARIO="${PROJECT_SOURCE_DIR}/scenarios/paper_chained.toml"
  SWARM_MCU_LEADER=${SWARM_MCU_LEADER}
  SWARM_MCU_FOLLOWER=${SWARM_MCU_FOLLOWER})
swarm_host(pil_replay_test)
# Also labelled integration: the asan preset (unit|integration) runs the replay code under
# AddressSanitizer and UndefinedBehaviorSanitizer. (gtest_add_tests, not discovery: a label
# list survives set_tests_properties, not the discovery script.)
gtest_add_tests(TARGET pil_replay_test TEST_PREFIX "mcu." TEST_LIST pil_replay_tests)
set_tests_properties(${pil_replay_tests} PROPERTIES LABELS "mcu;integration" TIMEOUT 300)

# The cross-built images and the tests on them are not needed under the sanitizers (the asan
# preset runs unit|integration only).
if(SWARM_SANITIZE)
  return()
endif()

# --- the cross build -------------------------------------------------------------------------
find_program(SWARM_ARM_GXX arm-none-eabi-g++)
find_program(SWARM_ARM_NM arm-none-eabi-nm)
find_program(SWARM_ARM_SIZE arm-none-eabi-size)
find_program(SWARM_QEMU_ARM qemu-system-arm)
find_program(SWARM_MCU_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SWARM_ARM_GXX OR NOT SWARM_ARM_NM OR NOT SWARM_ARM_SIZE OR NOT SWARM_QEMU_ARM
   OR NOT SWARM_MCU_PYTHON)
  # Never a silent skip: the tests exist and say what is missing.
  message(WARNING "tests/mcu: arm-none-eabi-g++/nm/size, qemu-system-arm or python3 not found "
                  "(bash tools/setup.sh installs them): the mcu tests will fail")
  add_test(NAME mcu.toolchain
           COMMAND ${CMAKE_COMMAND} -E echo "mcu: cross toolchain or QEMU missing: run tools/setup.sh")
  set_tests_properties(mcu.toolchain PROPERTIES LABELS mcu WILL_FAIL TRUE)
  return()
endif()

include(ExternalProject)
set(SWARM_MCU_M4F_DIR ${CMAKE_BINARY_DIR}/mcu/cortex-m4f)
set(SWARM_MCU_M4F_ELF ${SWARM_MCU_M4F_DIR}/images/swarm_fw_pil.elf)
set(SWARM_MCU_M4F_CANARY ${SWARM_MCU_M4F_DIR}/images/swarm_heap_canary.elf)
set(SWARM_MCU_M4F_METER ${SWARM_MCU_M4F_DIR}/images/swarm_registration_meter.elf)
set(SWARM_MCU_M4F_FRAME_METER ${SWARM_MCU_M4F_DIR}/images/swarm_frame_meter.elf)
ExternalProject_Add(swarm_mcu_cortex_m4f
  SOURCE_DIR ${PROJECT_SOURCE_DIR}
  BINARY_DIR ${SWARM_MCU_M4F_DIR}
  CMAKE_ARGS
    -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/cmake/arm-none-eabi-cortex-m4f.cmake
    -DCMAKE_BUILD_TYPE=${SWARM_MCU_BUILD_TYPE}
    -DSWARM_MAX_AGENTS=${SWARM_MAX_AGENTS}
    -DSWARM_MCU_BOARD=mps2-an386
  BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR>
                --target swarm_fw_pil swarm_heap_canary swarm_registration_meter swarm_frame_meter
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON
  BUILD_BYPRODUCTS ${SWARM_MCU_M4F_ELF} ${SWARM_MCU_M4F_CANARY} ${SWARM_MCU_M4F_METER}
                   ${SWARM_MCU_M4F_FRAME_METER}
  USES_TERMINAL_CONFIGURE ON
  USES_TERMINAL_BUILD ON)

if(SWARM_MCU_CORTEX_M7)
  set(SWARM_MCU_M7_DIR ${CMAKE_BINARY_DIR}/mcu/cortex-m7)
  set(SWARM_MCU_M7_ELF ${SWARM_MCU_M7_DIR}/images/swarm_fw_pil.elf)
  ExternalProject_Add(swarm_mcu_cortex_m7
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${SWARM_MCU_M7_DIR}
    CMAKE_ARGS
      -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/cmake/arm-none-eabi-cortex-m7.cmake
      -DCMAKE_BUILD_TYPE=${SWARM_MCU_BUILD_TYPE}
      -DSWARM_MAX_AGENTS=${SWARM_MAX_AGENTS}
      -DSWARM_MCU_BOARD=mps2-an500
    BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> --target swarm_fw_pil
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON
    BUILD_BYPRODUCTS ${SWARM_MCU_M7_ELF}
    USES_TERMINAL_CONFIGURE ON
    USES_TERMINAL_BUILD ON)
endif()

# --- tests on the image ----------------------------------------------------------------------
set(pil_common
  --record $<TARGET_FILE:swarm_pil_record> --check $<TARGET_FILE:swarm_pil_check>
  --qemu ${SWARM_QEMU_ARM} --machine mps2-an386 --elf ${SWARM_MCU_M4F_ELF}
  --scenario ${SWARM_MCU_SCENARIO} --timeout 300)
set(modes_arg)
if(SWARM_MCU_REQUIRE_MODES)
  set(modes_arg --require-modes ${SWARM_MCU_REQUIRE_MODES})
endif()

add_test(NAME mcu.pil_leader
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pil_run.sh ${pil_common} ${modes_arg}
                 --agents ${SWARM_MCU_LEADER} --work ${CMAKE_CURRENT_BINARY_DIR}/pil_leader)
add_test(NAME mcu.pil_follower
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pil_run.sh ${pil_common} ${modes_arg}
                 --agents ${SWARM_MCU_FOLLOWER} --work ${CMAKE_CURRENT_BINARY_DIR}/pil_follower)

if(SWARM_MCU_CORTEX_M7)
  # The same traces through the Cortex-M7 build on mps2-an500: another core, another FPU
  # (FPv5), another instruction schedule; the outputs must still be identical.
  add_test(NAME mcu.pil_cortex_m7
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pil_run.sh
                   --record $<TARGET_FILE:swarm_pil_record> --check $<TARGET_FILE:swarm_pil_check>
                   --qemu ${SWARM_QEMU_ARM} --machine mps2-an500 --elf ${SWARM_MCU_M7_ELF}
                   --scenario ${SWARM_MCU_SCENARIO} --timeout 300 ${modes_arg}
                   --agents "${SWARM_MCU_LEADER} ${SWARM_MCU_FOLLOWER}" --name m7
                   --work ${CMAKE_CURRENT_BINARY_DIR}/pil_cortex_m7)
  set_tests_properties(mcu.pil_cortex_m7 PROPERTIES LABELS mcu TIMEOUT 900)
endif()

add_test(NAME mcu.no_heap_elf
         COMMAND ${SWARM_MCU_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_elf_no_heap.py
                 --nm ${SWARM_ARM_NM} --elf ${SWARM_MCU_M4F_ELF}
                 --map ${SWARM_MCU_M4F_DIR}/images/swarm_fw_pil.map)
add_test(NAME mcu.no_heap_elf_catches
         COMMAND ${SWARM_MCU_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_elf_no_heap.py
                 --nm ${SWARM_ARM_NM} --elf ${SWARM_MCU_M4F_CANARY}
                 --map ${SWARM_MCU_M4F_DIR}/images/swarm_heap_canary.map --expect-heap)

add_test(NAME mcu.image_fits
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/image_fits.sh ${SWARM_ARM_SIZE} ${SWARM_ARM_NM}
                 ${SWARM_MCU_M4F_ELF} ${SWARM_MCU_PART_FLASH} ${SWARM_MCU_PART_RAM})

set(budget_common ${pil_common}
  --core-hz ${SWARM_MCU_BUDGET_CORE_HZ} --cpi ${SWARM_MCU_BUDGET_CPI}
  --fraction ${SWARM_MCU_BUDGET_FRACTION} --target ${SWARM_MCU_BUDGET_TARGET})
add_test(NAME mcu.step_budget
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/step_budget.sh ${budget_common} ${modes_arg}
                 --agents "${SWARM_MCU_BUDGET_AGENTS}" --name n5
                 --max-instructions ${SWARM_MCU_STEP_MAX_INSTRUCTIONS}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/step_budget
                 --report ${CMAKE_CURRENT_BINARY_DIR}/step_budget.md
                 --title "Step budget, reference scenario")
# The leader, the first follower and the last two (the ends of the legs). The reference scenario
# is laid out for 5 agents: at 64 the swarm does not re-form within it (the V is far wider than
# the obstacle field; docs/MCU.md), but the leader goes through its whole Turn-Back
# registration, its heaviest work, and that is required of it here.
math(EXPR second_last "${SWARM_MCU_BUDGET_MAX_AGENTS} - 1")
set(max_agents 1 2 ${second_last} ${SWARM_MCU_BUDGET_MAX_AGENTS})
list(REMOVE_DUPLICATES max_agents)
list(FILTER max_agents INCLUDE REGEX "^[1-9][0-9]*$")
list(JOIN max_agents " " max_agents)
add_test(NAME mcu.step_budget_max
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/step_budget.sh ${budget_common}
                 --agents "${max_agents}" --require-modes formation,reshape,turn_back
                 --require-modes-of 1
                 --swarm-size ${SWARM_MCU_BUDGET_MAX_AGENTS} --name n${SWARM_MCU_BUDGET_MAX_AGENTS}
                 --max-instructions ${SWARM_MCU_STEP_MAX_INSTRUCTIONS_AT_MAX}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/step_budget_max
                 --report ${CMAKE_CURRENT_BINARY_DIR}/step_budget_max.md
                 --title "Step budget, reference scenario at ${SWARM_MCU_BUDGET_MAX_AGENTS} agents")

# Keyed (issue 12): the scenario flown with the test key and replayed on a copy of the image
# whose key slot tools/provision_key.py provisioned; outputs identical bit for bit, as above.
set(keyed_args --key-file ${PROJECT_SOURCE_DIR}/scenarios/keys/test_swarm.key
    --provision ${PROJECT_SOURCE_DIR}/tools/provision_key.py)
add_test(NAME mcu.step_budget_keyed
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/step_budget.sh ${budget_common} ${modes_arg}
                 ${keyed_args} --agents "${SWARM_MCU_BUDGET_AGENTS}" --name n5
                 --max-instructions ${SWARM_MCU_STEP_MAX_INSTRUCTIONS_KEYED}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/step_budget_keyed
                 --report ${CMAKE_CURRENT_BINARY_DIR}/step_budget_keyed.md
                 --title "Step budget, reference scenario, frames secured")
add_test(NAME mcu.step_budget_keyed_max
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/step_budget.sh ${budget_common} ${keyed_args}
                 --agents "${max_agents}" --require-modes formation,reshape,turn_back
                 --require-modes-of 1
                 --swarm-size ${SWARM_MCU_BUDGET_MAX_AGENTS} --name n${SWARM_MCU_BUDGET_MAX_AGENTS}
                 --max-instructions ${SWARM_MCU_STEP_MAX_INSTRUCTIONS_KEYED_AT_MAX}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/step_budget_keyed_max
                 --report ${CMAKE_CURRENT_BINARY_DIR}/step_budget_keyed_max.md
                 --title "Step budget, reference scenario at ${SWARM_MCU_BUDGET_MAX_AGENTS} agents, frames secured")
# The keyed trace on the image as built (empty key slot: classic frames) must differ: the
# keyed runs above prove the key slot is what makes them identical.
add_test(NAME mcu.pil_keyed_unprovisioned_differs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pil_run.sh ${pil_common}
                 --key-file ${PROJECT_SOURCE_DIR}/scenarios/keys/test_swarm.key --provision none
                 --agents ${SWARM_MCU_FOLLOWER} --name unprovisioned
                 --work ${CMAKE_CURRENT_BINARY_DIR}/pil_keyed_unprovisioned)
set_tests_properties(mcu.pil_keyed_unprovisioned_differs PROPERTIES LABELS mcu TIMEOUT 900
                     WILL_FAIL TRUE)

add_test(NAME mcu.registration_work_meter
         COMMAND ${SWARM_MCU_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/registration_meter.py
                 --qemu ${SWARM_QEMU_ARM} --machine mps2-an386 --elf ${SWARM_MCU_M4F_METER}
                 --max-agents ${SWARM_MAX_AGENTS}
                 --max-instructions-per-unit ${SWARM_MCU_WORK_UNIT_MAX_INSTRUCTIONS}
                 --max-step-instructions ${SWARM_MCU_REGISTRATION_STEP_MAX_INSTRUCTIONS}
                 --report ${CMAKE_CURRENT_BINARY_DIR}/registration_work_meter.md)

add_test(NAME mcu.frame_meter
         COMMAND ${SWARM_MCU_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/frame_meter.py
                 --qemu ${SWARM_QEMU_ARM} --machine mps2-an386 --elf ${SWARM_MCU_M4F_FRAME_METER}
                 --max-frame-instructions ${SWARM_MCU_FRAME_MAX_INSTRUCTIONS}
                 --report ${CMAKE_CURRENT_BINARY_DIR}/frame_meter.md)

# docs/MCU.md's step-budget and registration tables are what these tests measured
# (tools/mcu_doc.py writes them; this fails when they are stale).
add_test(NAME mcu.docs_current
         COMMAND ${SWARM_MCU_PYTHON} ${PROJECT_SOURCE_DIR}/tools/mcu_doc.py
                 --build ${CMAKE_BINARY_DIR} --doc ${PROJECT_SOURCE_DIR}/docs/MCU.md --check)
set_tests_properties(mcu.docs_current PROPERTIES
                     DEPENDS "mcu.step_budget;mcu.step_budget_max;mcu.step_budget_keyed;mcu.step_budget_keyed_max;mcu.registration_work_meter;mcu.frame_meter")

set_tests_properties(mcu.pil_leader mcu.pil_follower mcu.no_heap_elf mcu.no_heap_elf_catches
                     mcu.image_fits mcu.step_budget mcu.step_budget_max
                     mcu.step_budget_keyed mcu.step_budget_keyed_max
                     mcu.registration_work_meter mcu.frame_meter mcu.docs_current
                     PROPERTIES LABELS mcu TIMEOUT 900)

# Text checks of the sources themselves. Debian's interpreter runs the Python checks (the
# `python3` first on PATH may be a pyenv shim); they need only the standard library.
find_program(SWARM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SWARM_SYSTEM_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(SWARM_SYSTEM_PYTHON ${Python3_EXECUTABLE})
endif()

set(checker ${PROJECT_SOURCE_DIR}/tools/check_freestanding.py)

# firmware/, can_protocol/, hal/ (minus host-only backends) stay freestanding.
add_test(NAME lint.freestanding COMMAND ${SWARM_SYSTEM_PYTHON} ${checker} --root ${PROJECT_SOURCE_DIR})

# The checker reports every rule on deliberately bad fixtures, and nothing on look-alikes.
add_test(NAME lint.freestanding_catches
         COMMAND ${SWARM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_fixtures.py ${checker}
                 ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)

# Every C++ file is formatted as .clang-format says.
add_test(NAME lint.clang_format
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_clang_format.sh ${PROJECT_SOURCE_DIR})

set_tests_properties(lint.freestanding lint.freestanding_catches lint.clang_format
                     PROPERTIES LABELS unit TIMEOUT 120)

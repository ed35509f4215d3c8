# swarm_python_decode_test(<name> <log file> [FIXTURES_REQUIRED <fixture>...] [LABELS <label>...])
#
# Adds a CTest test (label "integration" unless LABELS given) that decodes <log file> (a
# candump -L log) both with swarm_decode and, independently, with python-can + canmatrix
# reading can_protocol/swarm.dbc, and fails on any difference (tests/tooling/decode_with_python.py).
# Use FIXTURES_REQUIRED to name the test that writes the log, e.g. a simulator run.
#
# Defined in tests/tooling (added after tests/integration): from elsewhere, first
#   include(${PROJECT_SOURCE_DIR}/tests/tooling/SwarmPythonDecodeTest.cmake)
include_guard(GLOBAL)

# Debian's interpreter: python3-can and python3-canmatrix are Debian packages (the `python3`
# first on PATH may be a pyenv shim without them). Same lookup as tests/lint.
find_program(SWARM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SWARM_SYSTEM_PYTHON)
  message(FATAL_ERROR "/usr/bin/python3 (with python3-can, python3-canmatrix) is required")
endif()
set(_swarm_python_decode_script ${CMAKE_CURRENT_LIST_DIR}/decode_with_python.py)

function(swarm_python_decode_test name log_file)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "FIXTURES_REQUIRED;LABELS")
  if(NOT arg_LABELS)
    set(arg_LABELS integration)
  endif()
  add_test(NAME ${name}
           COMMAND ${SWARM_SYSTEM_PYTHON} ${_swarm_python_decode_script}
                   --log ${log_file}
                   --dbc ${PROJECT_SOURCE_DIR}/can_protocol/swarm.dbc
                   --decoder $<TARGET_FILE:swarm_decode>)
  set_tests_properties(${name} PROPERTIES LABELS "${arg_LABELS}")
  if(arg_FIXTURES_REQUIRED)
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED "${arg_FIXTURES_REQUIRED}")
  endif()
endfunction()

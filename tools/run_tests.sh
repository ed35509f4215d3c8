#!/usr/bin/env bash
# The project's whole test run, as CI runs it (.ci/run):
#   1. tools/setup.sh                        packages
#   2. preset default: configure, build, ctest (every label; the build also cross-builds the
#      Cortex-M images for label mcu: PIL under QEMU, no-heap ELF, size, step budget, docs/MCU.md)
#   3. preset asan:    configure, build, ctest (labels unit|integration, set in the preset)
#   4. preset cortex-m4f: configure, build   (freestanding libraries and the image, arm-none-eabi-g++)
# Stages after a failure still run unless they depend on it, so one log shows every problem;
# the exit status is nonzero if any stage failed.
#
# Knobs (CI sets none of them):
#   SWARM_SKIP_ASAN=1     skip stage 3
#   SWARM_JOBS=N          build and ctest parallelism (default 2: the machines have 2 cores)
#   SWARM_TEST_TIMEOUT=S  per-test timeout in seconds (default 600)
set -uo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
ROOT=$(pwd)
JOBS=${SWARM_JOBS:-2}
TIMEOUT=${SWARM_TEST_TIMEOUT:-600}
# UBSan reports without a stack trace are hard to act on.
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}

declare -a NAMES=() RESULTS=() SECONDS_TAKEN=()
FAILED=0
declare -A STATUS=()

# stage NAME [needs=OTHER] -- COMMAND...
stage() {
  local name=$1
  shift
  local needs=""
  if [[ "${1:-}" == needs=* ]]; then
    needs=${1#needs=}
    shift
  fi
  [ "${1:-}" = "--" ] && shift
  NAMES+=("$name")
  if [ -n "$needs" ] && [ "${STATUS[$needs]:-}" != "ok" ]; then
    printf '\n==== %s: skipped (%s did not pass)\n' "$name" "$needs"
    STATUS[$name]=skipped
    RESULTS+=("SKIPPED (needs $needs)")
    SECONDS_TAKEN+=("-")
    return 0
  fi
  printf '\n==== %s: %s\n' "$name" "$*"
  local start end rc
  start=$(date +%s)
  "$@"
  rc=$?
  end=$(date +%s)
  SECONDS_TAKEN+=("$((end - start))s")
  if [ "$rc" -eq 0 ]; then
    STATUS[$name]=ok
    RESULTS+=("ok")
  else
    STATUS[$name]=failed
    RESULTS+=("FAILED (exit $rc)")
    FAILED=1
    printf '==== %s FAILED (exit %d)\n' "$name" "$rc"
  fi
}

summary() {
  printf '\n==== summary (%s)\n' "$ROOT"
  local i
  for i in "${!NAMES[@]}"; do
    printf '  %-20s %8s  %s\n' "${NAMES[$i]}" "${SECONDS_TAKEN[$i]}" "${RESULTS[$i]}"
  done
  if [ "$FAILED" -eq 0 ]; then
    printf '==== ALL PASSED\n'
  else
    printf '==== FAILED\n'
  fi
}

TOTAL_START=$(date +%s)

stage setup -- bash tools/setup.sh
if [ "${STATUS[setup]}" != "ok" ]; then
  summary
  exit 1
fi

stage configure:default -- cmake --preset default
stage build:default needs=configure:default -- cmake --build --preset default -j "$JOBS"
stage test:default needs=build:default -- \
  ctest --preset default --output-on-failure --no-tests=error -j "$JOBS" --timeout "$TIMEOUT"

if [ "${SWARM_SKIP_ASAN:-0}" = "1" ]; then
  printf '\n==== asan: skipped (SWARM_SKIP_ASAN=1)\n'
  NAMES+=("asan")
  RESULTS+=("SKIPPED (SWARM_SKIP_ASAN=1)")
  SECONDS_TAKEN+=("-")
else
  stage configure:asan -- cmake --preset asan
  stage build:asan needs=configure:asan -- cmake --build --preset asan -j "$JOBS"
  stage test:asan needs=build:asan -- \
    ctest --preset asan --output-on-failure --no-tests=error -j "$JOBS" --timeout "$TIMEOUT"
fi

stage configure:cortex-m4f -- cmake --preset cortex-m4f
stage build:cortex-m4f needs=configure:cortex-m4f -- cmake --build --preset cortex-m4f -j "$JOBS"

summary
printf '  total %ss\n' "$(($(date +%s) - TOTAL_START))"
exit "$FAILED"

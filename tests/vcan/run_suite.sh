#!/usr/bin/env bash
# vcan.suite: clears the suite's output (no stale verdict may pass), then runs suite.sh once
# where vcan exists (tools/vcan_run: directly, or inside user-mode Linux).
#   run_suite.sh OUT_DIR BUILD_DIR SOURCE_DIR REFERENCE_SCENARIO CHECK...
set -u
out=${1:?out dir}
src=${3:?source dir}
rm -rf "$out"
mkdir -p "$out"
exec "$src/tools/vcan_run" --timeout 1500 -- bash "$src/tests/vcan/suite.sh" "$@"

#!/usr/bin/env bash
# Reports one check of the vcan suite (suite.sh, run once by the test vcan.suite):
#   verdict.sh OUT_DIR CHECK      exit 0 if the check passed, 1 if it failed or did not run
set -u
f=$1/verdicts/$2
if [ ! -f "$f" ]; then
  echo "vcan.$2: no verdict in $f: the suite did not run this check (see the output of vcan.suite)"
  exit 1
fi
cat "$f"
[ "$(head -1 "$f")" = PASS ]

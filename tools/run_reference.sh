#!/usr/bin/env bash
# Reproduces the reference run: installs packages, builds preset `default`, flies the
# reference scenario in the lockstep simulator and writes everything to out/reference/.
#
#   bash tools/run_reference.sh
#
# Knobs: SWARM_JOBS=N (build parallelism, default 2).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
JOBS=${SWARM_JOBS:-2}
OUT=out/reference
SIM=build/default/sim_host/swarm_sim

log() { printf '\n==== %s\n' "$*"; }
die() {
  printf 'run_reference: error: %s\n' "$*" >&2
  exit 1
}

log "setup"
bash tools/setup.sh

log "configure + build (preset default)"
cmake --preset default
cmake --build --preset default -j "$JOBS"
[ -x "$SIM" ] || die "$SIM was not built"

SCENARIO=scenarios/paper.toml
FALLBACK=""
if [ ! -f "$SCENARIO" ]; then
  FALLBACK=" (fallback: scenarios/paper.toml does not exist)"
  [ -f scenarios/v_flight_5.toml ] || die "neither scenarios/paper.toml nor scenarios/v_flight_5.toml exists"
  printf 'run_reference: NOTE: %s does not exist; falling back to scenarios/v_flight_5.toml\n' \
    "$SCENARIO"
  SCENARIO=scenarios/v_flight_5.toml
fi

log "simulate $SCENARIO -> $OUT"
rm -rf "$OUT"
mkdir -p "$OUT"
"$SIM" --scenario "$SCENARIO" --out "$OUT"

# ---------------------------------------------------------------------------------------------
# TODO(lead): report step. Wire the report tool here once it exists, e.g.
#   build/default/tools/swarm_report/swarm_report --in "$OUT" --out "$OUT/report"
# and/or the independent Python check, run with Debian's interpreter (/usr/bin/python3,
# not the pyenv shim first on PATH). Until then this step only says whether a tool is there.
report_step() {
  local tool
  tool=$(find build/default/tools -type f -perm -u+x -name '*report*' 2>/dev/null | head -n 1)
  if [ -n "$tool" ]; then
    printf 'run_reference: TODO: found %s but the report step is not wired yet\n' "$tool"
  else
    printf 'run_reference: TODO: no report tool yet (build/default/tools/*report*); skipped\n'
  fi
}
log "report"
report_step
# ---------------------------------------------------------------------------------------------

log "done: scenario $SCENARIO$FALLBACK"
printf 'outputs in %s/%s:\n' "$ROOT" "$OUT"
find "$OUT" -type f | sort | sed 's/^/  /'

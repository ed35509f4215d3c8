#!/usr/bin/env bash
# Reproduces the reference run: installs packages, builds preset `default`, flies the paper's
# scenario (scenarios/paper.toml) with DFRPSR and with the sense & avoid baseline, decodes the
# CAN log and writes the report (figures like the paper's, a table beside the paper's numbers)
# and, for each run, a replay page and a video (tools/swarm_replay.py) to out/reference/.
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
[ -f "$SCENARIO" ] || die "$SCENARIO is missing"

log "simulate $SCENARIO with DFRPSR -> $OUT/dfrpsr"
rm -rf "$OUT"
mkdir -p "$OUT"
"$SIM" --scenario "$SCENARIO" --out "$OUT/dfrpsr" --algorithm dfrpsr
log "simulate $SCENARIO with sense & avoid (the paper's baseline) -> $OUT/sense_avoid"
"$SIM" --scenario "$SCENARIO" --out "$OUT/sense_avoid" --algorithm sense_avoid

log "decode the DFRPSR run's CAN log -> $OUT/dfrpsr/frames.txt"
build/default/tools/swarm_decode/swarm_decode "$OUT/dfrpsr/frames.log" > "$OUT/dfrpsr/frames.txt"

log "report (figures like the paper's, numbers beside the paper's) -> $OUT/report"
/usr/bin/python3 tools/swarm_report.py --dfrpsr "$OUT/dfrpsr" --sense-avoid "$OUT/sense_avoid" \
  --scenario "$SCENARIO" --out "$OUT/report"

log "replay page and video of each run -> $OUT/{dfrpsr,sense_avoid}/replay.{html,mp4,gif}"
for run in dfrpsr sense_avoid; do
  /usr/bin/python3 tools/swarm_replay.py page "$OUT/$run" --scenario "$SCENARIO" --quiet
  /usr/bin/python3 tools/swarm_replay.py video "$OUT/$run" --scenario "$SCENARIO" --speed 10 --quiet
done

log "done: scenario $SCENARIO"
printf 'outputs in %s/%s:\n' "$ROOT" "$OUT"
find "$OUT" -type f | sort | sed 's/^/  /'

#!/usr/bin/env bash
# Reproduces the reference runs: installs packages, builds preset `default`, flies the paper's
# run with DFRPSR and with the sense & avoid baseline in both of its readings and with both
# slot references, decodes the CAN log and writes the report (figures like the paper's, a
# table beside the paper's numbers) and replay pages and videos (tools/swarm_replay.py) to
# out/reference/:
#
#   scenarios/paper_obsang_pos.toml          -> out/reference/obsang_pos/{dfrpsr,sense_avoid}
#       the gap on the ObsAng > 0 side, 4 agents: the case the paper's numbers point to, the
#       report's reference (docs/REPORT.md, "Which scenario is the reference")
#   scenarios/paper.toml                     -> out/reference/{dfrpsr,sense_avoid}
#       ObsAng < 0 (Figure 1(a)), 5 agents: the project's reference flight (tests, MCU, replay)
#   scenarios/paper_obsang_pos_chained.toml  -> out/reference/obsang_pos_chained/{...}
#   scenarios/paper_chained.toml             -> out/reference/chained/{...}
#       the same two with the paper's chained leader-follower V ([swarm] slot_reference)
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

fly() {  # fly SCENARIO DIR: both algorithms into DIR/dfrpsr and DIR/sense_avoid
  local scenario=$1 dir=$2
  [ -f "$scenario" ] || die "$scenario is missing"
  log "simulate $scenario with DFRPSR -> $dir/dfrpsr"
  "$SIM" --scenario "$scenario" --out "$dir/dfrpsr" --algorithm dfrpsr
  log "simulate $scenario with sense & avoid (the paper's baseline) -> $dir/sense_avoid"
  "$SIM" --scenario "$scenario" --out "$dir/sense_avoid" --algorithm sense_avoid
}

rm -rf "$OUT"
mkdir -p "$OUT"
REFERENCE=scenarios/paper_obsang_pos.toml
fly "$REFERENCE" "$OUT/obsang_pos"
fly scenarios/paper_obsang_pos_chained.toml "$OUT/obsang_pos_chained"
SCENARIO=scenarios/paper.toml
fly "$SCENARIO" "$OUT"
fly scenarios/paper_chained.toml "$OUT/chained"

log "decode the DFRPSR runs' CAN logs -> frames.txt"
for run in "$OUT/obsang_pos/dfrpsr" "$OUT/dfrpsr"; do
  build/default/tools/swarm_decode/swarm_decode "$run/frames.log" > "$run/frames.txt"
done

log "report (figures like the paper's, numbers beside the paper's) -> $OUT/report"
/usr/bin/python3 tools/swarm_report.py \
  --dfrpsr "$OUT/obsang_pos/dfrpsr" --sense-avoid "$OUT/obsang_pos/sense_avoid" \
  --scenario "$REFERENCE" --label "ObsAng > 0, 4 agents" \
  --variant "ObsAng > 0, 4 agents, chained V=$OUT/obsang_pos_chained/dfrpsr,$OUT/obsang_pos_chained/sense_avoid" \
  --variant "ObsAng < 0, 5 agents, paper.toml=$OUT/dfrpsr,$OUT/sense_avoid" \
  --variant "ObsAng < 0, 5 agents, chained V=$OUT/chained/dfrpsr,$OUT/chained/sense_avoid" \
  --out "$OUT/report"

log "replay page and video of each paper.toml run -> $OUT/{dfrpsr,sense_avoid}/replay.{html,mp4,gif}"
for run in dfrpsr sense_avoid; do
  /usr/bin/python3 tools/swarm_replay.py page "$OUT/$run" --scenario "$SCENARIO" --quiet
  /usr/bin/python3 tools/swarm_replay.py video "$OUT/$run" --scenario "$SCENARIO" --speed 10 --quiet
done
log "replay page of each other run -> $OUT/*/{dfrpsr,sense_avoid}/replay.html"
for dir in obsang_pos obsang_pos_chained chained; do
  for run in dfrpsr sense_avoid; do
    /usr/bin/python3 tools/swarm_replay.py page "$OUT/$dir/$run" --quiet
  done
done

log "done: reference $REFERENCE; also $SCENARIO and the chained V of both"
printf 'outputs in %s/%s:\n' "$ROOT" "$OUT"
find "$OUT" -type f | sort | sed 's/^/  /'

#!/usr/bin/env bash
# mirror_capture: how much of a mirror-mode run (swarm_sim --can vcan0) a candump capture
# holds, at which pace, with which reader; the table of docs/HOSTED_NODES.md ("Capturing a
# mirror run completely").
#
#   tools/mirror_capture.sh [--scenario FILE] [--duration S] [--paces "full 20 10 5 2"]
#                           [--readers "file line big pipe"] [--repeat N] [--update-doc]
#                           [--out DIR]
#
# For every pace and reader it flies the scenario N times (--repeat, default 1; the numbers
# move with the machine's load, so a row gives the range) in mirror mode with that one reader on
# vcan0, waits until the capture stops growing, and counts: the frames of frames.log, the
# frames the kernel looped back to the simulator (echoed), the frames the capture holds and
# whether they are frames.log's in order, and the drops the reader's socket counted
# (candump -d, SO_RXQ_OVFL). Readers:
#   file  candump -L vcan0 > FILE                 stdout block-buffered, default receive buffer
#   line  stdbuf -oL candump -L vcan0 > FILE      line-buffered, as candump on a terminal
#   big   stdbuf -oL candump -L -r 8388608 vcan0  line-buffered, 8 MiB receive buffer (root)
#   pipe  candump -L vcan0 | swarm_decode -       the README's live view
# Where vcan0 does not exist it runs itself through tools/vcan_run (user-mode Linux here).
# --update-doc rewrites the generated table in docs/HOSTED_NODES.md; the table names the
# commit and the machine.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
scenario=scenarios/paper.toml
duration=""
paces="full 20 10 5 2"
readers="file line big pipe"
repeat=1
update_doc=0
out=$ROOT/out/mirror_capture
args=("$@")
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --paces) paces=$2; shift 2 ;;
    --readers) readers=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --update-doc) update_doc=1; shift ;;
    --out) out=$2; shift 2 ;;
    -h | --help) sed -n '2,27p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "mirror_capture: unknown option $1" >&2; exit 2 ;;
  esac
done
SIM=$ROOT/build/default/sim_host/swarm_sim
DEC=$ROOT/build/default/tools/swarm_decode/swarm_decode
[ -x "$SIM" ] || { echo "mirror_capture: build first ($SIM)" >&2; exit 2; }

if [ ! -e /sys/class/net/vcan0 ]; then
  # Outside: measure in the guest, then (optionally) put the table into the doc here.
  mkdir -p "$out"
  "$ROOT/tools/vcan_run" --timeout 3600 -- bash "$0" "${args[@]}" --out "$out" || exit $?
  if [ "$update_doc" -eq 1 ]; then
    /usr/bin/python3 - "$ROOT/docs/HOSTED_NODES.md" "$out/table.md" <<'EOF'
import sys
doc, table = sys.argv[1], open(sys.argv[2]).read()
text = open(doc).read()
begin = "<!-- BEGIN GENERATED: tools/mirror_capture.sh -->\n"
end = "<!-- END GENERATED -->"
a = text.index(begin) + len(begin)
b = text.index(end, a)
open(doc, "w").write(text[:a] + table + text[b:])
print("mirror_capture: updated " + doc)
EOF
  fi
  exit 0
fi

mkdir -p "$out"
frames_of() { awk '$1 !~ /^DROPCOUNT/ && $3 !~ /^7FF#/ && NF >= 3 { print $3 }' "$1"; }

# Waits until FILE stops growing for 1.5 s (the reader has drained its socket), at most 120 s.
wait_quiet() {
  local file=$1 last=-1 same=0 n i
  for ((i = 0; i < 1200; ++i)); do
    n=$(stat -c %s "$file" 2>/dev/null || echo 0)
    if [ "$n" = "$last" ]; then
      same=$((same + 1))
      [ "$same" -ge 15 ] && return 0
    else
      same=0
      last=$n
    fi
    sleep 0.1
  done
}

# Starts the reader into capture file $2: sets cpid (candump) and dpid (swarm_decode, pipe).
start_reader() {
  dpid=""
  case "$1" in
    file) candump -L -d vcan0 >"$2" 2>/dev/null & ;;
    line) stdbuf -oL candump -L -d vcan0 >"$2" 2>/dev/null & ;;
    big) stdbuf -oL candump -L -d -r 8388608 vcan0 >"$2" 2>/dev/null & ;;
    pipe)
      mkfifo "$2.fifo"
      "$DEC" - <"$2.fifo" >"$2" 2>"$2.err" &
      dpid=$!
      candump -L vcan0 >"$2.fifo" 2>/dev/null &
      ;;
  esac
  cpid=$!
}

# One run: sets wall, n, echoed, retries, got, drops, same.
measure() {
  local pace=$1 reader=$2 d=$3
  rm -rf "$d"
  mkdir -p "$d"
  start_reader "$reader" "$d/capture"
  sleep 0.5
  local pace_args=() dur_args=()
  [ "$pace" != full ] && pace_args=(--realtime "$pace")
  [ -n "$duration" ] && dur_args=(--duration "$duration")
  local t0 t1 rc
  t0=$(date +%s.%N)
  "$SIM" -s "$scenario" -o "$d/run" --can vcan0 -q --no-trace "${pace_args[@]}" "${dur_args[@]}" \
    2>"$d/sim.err"
  rc=$?
  t1=$(date +%s.%N)
  wait_quiet "$d/capture"
  # The kernel reports a socket's drops with the next frame it queues there: a marker frame
  # (7FF#, not counted) makes candump -d print the drops of the last burst too.
  cansend vcan0 7FF#
  wait_quiet "$d/capture"
  kill -INT "$cpid" 2>/dev/null
  wait "$cpid" 2>/dev/null
  [ -n "$dpid" ] && wait "$dpid" 2>/dev/null
  n=$(wc -l <"$d/run/frames.log")
  local both
  both=$(/usr/bin/python3 -c "import json,sys; b=json.load(open(sys.argv[1]))['swarm_bus']; print(b['echoed_frames'], b['write_retries'])" "$d/run/live.json")
  echoed=${both% *}
  retries=${both#* }
  awk '{print $3}' "$d/run/frames.log" >"$d/log.frames"
  if [ "$reader" = pipe ]; then
    # Decoded lines (no -d here: its DROPCOUNT lines are not candump -L syntax).
    got=$(wc -l <"$d/capture")
    drops="n/a"
    if [ "$got" -eq "$n" ]; then same=1; else same=0; fi
  else
    frames_of "$d/capture" >"$d/capture.frames"
    got=$(wc -l <"$d/capture.frames")
    drops=$(grep -o 'total drops [0-9]*' "$d/capture" | tail -1 | awk '{print $3}')
    drops=${drops:-0}
    if cmp -s "$d/capture.frames" "$d/log.frames"; then same=1; else same=0; fi
  fi
  wall=$(echo "$t1 - $t0" | bc)
  echo "mirror_capture: pace $pace, reader $reader: sim exit $rc, $n frames, echoed $echoed, captured $got, drops $drops, in order: $same" >&2
}

range() {  # numbers... -> "a" or "a-b"
  printf '%s\n' "$@" | sort -n | sed -n '1p;$p' | paste -sd' ' | awk '{ print ($1 == $2 || $2 == "") ? $1 : $1 "–" $2 }'
}

rows=()
for pace in $paces; do
  for reader in $readers; do
    walls=() gots=() dropss=() echoes=() waits=() ok=0
    for ((r = 1; r <= repeat; ++r)); do
      measure "$pace" "$reader" "$out/$pace-$reader-$r"
      walls+=("$wall") gots+=("$got") dropss+=("$drops") echoes+=("$echoed") waits+=("$retries")
      ok=$((ok + same))
    done
    wall_mean=$(printf '%s\n' "${walls[@]}" | awk '{ s += $1 } END { printf "%.1f", s / NR }')
    drop_text=n/a
    [ "$reader" != pipe ] && drop_text=$(range "${dropss[@]}")
    order_text="$ok of $repeat"
    [ "$reader" = pipe ] && order_text="$ok of $repeat (count)"
    rows+=("| $pace | $reader | $wall_mean | $n | $(range "${echoes[@]}") | $(range "${waits[@]}") | $(range "${gots[@]}") | $drop_text | $order_text |")
  done
done

commit=$(git -C "$ROOT" rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
git -C "$ROOT" diff --quiet HEAD -- 2>/dev/null || commit="$commit (with local changes)"
{
  echo "<!-- Generated by tools/mirror_capture.sh; run it again rather than editing. -->"
  echo "Measured on commit $commit, $(date -u +%Y-%m-%d), $(uname -r) ($(uname -m)), $(nproc) CPU,"
  echo "$(basename "$scenario")${duration:+ for $duration s}; rmem_default $(cat /proc/sys/net/core/rmem_default) bytes."
  echo
  echo "$repeat run(s) per row; ranges over the runs."
  echo
  echo "| pace (--realtime) | reader | run wall s (mean) | frames.log | echoed | write waits | captured | reader drops | capture = frames.log |"
  echo "|---|---|---|---|---|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
} >"$out/table.md"
cat "$out/table.md"

#!/usr/bin/env bash
# The vcan checks, all in one run where vcan0 (classic) and vcan1 (CAN FD) exist: CTest runs
# it once through tools/vcan_run (one user-mode Linux boot) and reports each check's verdict as
# its own test (tests/vcan/verdict.sh).
#
#   suite.sh OUT_DIR BUILD_DIR SOURCE_DIR REFERENCE_SCENARIO [CHECK...]
#
# Every check writes OUT_DIR/verdicts/<check> (first line PASS or FAIL, then the reason) and
# keeps its files in OUT_DIR/<check>/ and its output in OUT_DIR/<check>.log. Every command has
# a timeout: nothing here can hang. Exit status 0 when every check left a verdict.
set -uo pipefail

OUT=${1:?out dir}
BUILD=${2:?build dir}
SRC=${3:?source dir}
REFERENCE=${4:?reference scenario}
shift 4

SIM=$BUILD/sim_host/swarm_sim
NODE=$BUILD/sim_host/swarm_node
PORT_TEST=$BUILD/tests/vcan/vcan_port_test
ATTACK=$BUILD/tests/vcan/attack_frames
PREEMPT=$BUILD/tests/vcan/preempt_filter
V5=$SRC/scenarios/v_flight_5.toml
SEC5=$SRC/scenarios/secured_v_flight_5.toml
KEY=$SRC/scenarios/keys/test_swarm.key
DECODE=$BUILD/tools/swarm_decode/swarm_decode
PY=/usr/bin/python3
SYNC_ID=00040000 # SYNC of the master (node 0): priority 0, type 0x01

mkdir -p "$OUT/verdicts"

note() { printf '[%s] %s\n' "$(date +%T)" "$*"; }
fail() {
  echo "FAIL: $*"
  return 1
}

# Waits until FILE has at least N lines (candump writes as it can), up to S seconds of the
# clock: not S*10 polls, since under user-mode Linux on a loaded machine starting a process
# (wc, grep) can take longer than the poll period, and the wait would stretch many times.
wait_lines() {
  local file=$1 n=$2 deadline=$((SECONDS + $3))
  while [ "$SECONDS" -lt "$deadline" ]; do
    [ "$(wc -l <"$file" 2>/dev/null || echo 0)" -ge "$n" ] && return 0
    sleep 0.1
  done
  [ "$(wc -l <"$file" 2>/dev/null || echo 0)" -ge "$n" ]
}

# Waits until FILE contains PATTERN, up to S seconds of the clock.
wait_for() {
  local file=$1 pattern=$2 deadline=$((SECONDS + $3))
  while [ "$SECONDS" -lt "$deadline" ]; do
    grep -q -- "$pattern" "$file" 2>/dev/null && return 0
    sleep 0.1
  done
  grep -q -- "$pattern" "$file" 2>/dev/null
}

# Starts `candump -L IFACE` into FILE and waits until it hears (a marker frame shows it is
# bound); prints its pid. The marker is a standard frame 7FF#; callers drop it.
start_candump() {
  local iface=$1 file=$2
  stdbuf -oL candump -L -r 8388608 "$iface" >"$file" 2>"$file.err" &
  local pid=$!
  local i
  for ((i = 0; i < 50; ++i)); do
    cansend "$iface" 7FF#
    grep -q ' 7FF#' "$file" 2>/dev/null && break
    sleep 0.1
  done
  echo "$pid"
}

# The id#data column of a candump -L log, without markers and (optionally) SYNC frames.
# (CAN FD frames are id##<flags>data.)
frames_of() { awk '$3 !~ /^7FF#/ { print $3 }' "$1"; }

node_pid() { sed -nE 's/^swarm_node [0-9]+: pid ([0-9]+),.*/\1/p' "$1" | head -1; }

verify() { "$PY" "$SRC/tests/vcan/verify.py" "$@"; }

# --- checks ---------------------------------------------------------------------------------------

check_port() {
  timeout 120 "$PORT_TEST" --gtest_brief=1 || fail "vcan_port_test failed (exit $?)"
}

check_cli() {
  local d=$OUT/cli rc
  mkdir -p "$d"
  timeout 30 "$NODE" --help >"$d/help.txt" || fail "swarm_node --help: exit $?" || return 1
  grep -q -- "--plant" "$d/help.txt" || fail "swarm_node --help does not list --plant" || return 1
  timeout 30 "$NODE" >/dev/null 2>&1
  rc=$?
  [ "$rc" -eq 2 ] || fail "swarm_node without arguments: exit $rc, expected 2" || return 1
  timeout 30 "$NODE" --scenario "$V5" --id 1 --can nosuch0 2>"$d/node_iface.err"
  rc=$?
  [ "$rc" -eq 5 ] || fail "swarm_node --can nosuch0: exit $rc, expected 5" || return 1
  grep -q "nosuch0: no such interface" "$d/node_iface.err" || fail "no clear message: $(cat "$d/node_iface.err")" || return 1
  timeout 30 "$NODE" --scenario "$V5" --id 9 2>"$d/node_id.err"
  rc=$?
  [ "$rc" -eq 2 ] || fail "swarm_node --id 9 of 5: exit $rc, expected 2" || return 1
  timeout 30 "$SIM" -s "$V5" --duration 1 -o "$d/a" --can nosuch0 -q 2>"$d/sim_iface.err"
  rc=$?
  [ "$rc" -eq 5 ] || fail "swarm_sim --can nosuch0: exit $rc, expected 5" || return 1
  grep -q "nosuch0: no such interface" "$d/sim_iface.err" || fail "no clear message: $(cat "$d/sim_iface.err")" || return 1
  timeout 30 "$SIM" -s "$V5" --hosted -o "$d/b" -q 2>/dev/null
  rc=$?
  [ "$rc" -eq 2 ] || fail "swarm_sim --hosted without --can: exit $rc, expected 2" || return 1
  timeout 30 "$SIM" -s "$V5" --duration 1 -o "$d/c" --can vcan0 --hosted --plant vcan0 -q 2>"$d/plant.err"
  rc=$?
  [ "$rc" -eq 5 ] || fail "swarm_sim --plant vcan0 (classic): exit $rc, expected 5" || return 1
  grep -q "vcan0: CAN FD needed" "$d/plant.err" || fail "no clear message: $(cat "$d/plant.err")" || return 1
  timeout 30 "$SIM" -s "$V5" --duration 1 -o "$d/d" --can vcan0 --hosted --start-timeout-ms 300 -q 2>"$d/none.err"
  rc=$?
  [ "$rc" -eq 5 ] || fail "swarm_sim --hosted without nodes: exit $rc, expected 5" || return 1
  grep -q "no Hello from node(s) 1, 2, 3, 4, 5 within 300 ms" "$d/none.err" || fail "no clear message: $(cat "$d/none.err")" || return 1
  echo "usage and interface errors: clear messages, exit codes 2 and 5"
}

# Mirror mode: a candump -L capture holds exactly the simulator's own log, in order.
check_mirror() {
  local d=$OUT/mirror cd_pid n
  mkdir -p "$d"
  cd_pid=$(start_candump vcan0 "$d/capture.log")
  timeout 300 "$SIM" -s "$V5" --duration 20 -o "$d/run" --can vcan0 -q || fail "swarm_sim --can vcan0: exit $?" || return 1
  n=$(wc -l <"$d/run/frames.log")
  [ "$n" -gt 1000 ] || fail "only $n frames in the log" || return 1
  wait_lines "$d/capture.log" $((n + 1)) 30
  kill "$cd_pid"
  wait "$cd_pid" 2>/dev/null
  frames_of "$d/capture.log" >"$d/capture.frames"
  frames_of "$d/run/frames.log" >"$d/log.frames"
  cmp -s "$d/capture.frames" "$d/log.frames" ||
    fail "capture ($(wc -l <"$d/capture.frames") frames) differs from frames.log ($n): $(diff "$d/capture.frames" "$d/log.frames" | head -5)" || return 1
  awk '$3 !~ /^7FF#/ && $2 != "vcan0" { bad = 1 } END { exit bad }' "$d/capture.log" || fail "capture names another interface" || return 1
  echo "candump -L vcan0 captured the $n frames of frames.log, same identifiers and data in the same order"
  verify mirror_echo "$d/run" || return 1

  # Frames others send on the interface join the simulated bus as an external node.
  local bad=0C800003#0011223344556677 sim_pid rc
  timeout 300 "$SIM" -s "$V5" --duration 6 --realtime 1 -o "$d/inject" --can vcan0 2>"$d/inject.err" &
  sim_pid=$!
  wait_for "$d/inject.err" " 10%)" 60 || { kill "$sim_pid"; fail "the run did not get going"; return 1; }
  cansend vcan0 "$bad"
  wait "$sim_pid"
  rc=$?
  [ "$rc" -eq 0 ] || fail "swarm_sim --can vcan0: exit $rc" || return 1
  verify mirror_inject "$d/inject" "$bad"
}

# Hosted-nodes mode with one process per agent: the reference scenario gives the in-process
# run's bytes, and vcan0 carries SYNC plus exactly the log's frames.
check_hosted_equal() {
  local d=$OUT/hosted_equal cd_pid n f t0 t1 t2
  mkdir -p "$d"
  t0=$(date +%s)
  timeout 300 "$SIM" -s "$REFERENCE" -o "$d/in_process" -q || fail "in-process run: exit $?" || return 1
  t1=$(date +%s)
  cd_pid=$(start_candump vcan0 "$d/capture.log")
  timeout 1200 "$SIM" -s "$REFERENCE" -o "$d/hosted" --can vcan0 --hosted --spawn "$NODE" ||
    fail "hosted run: exit $? ($(tail -3 "$d/hosted/hosted.json" 2>/dev/null))" || return 1
  t2=$(date +%s)
  for f in frames.log trace.csv metrics.json; do
    cmp "$d/in_process/$f" "$d/hosted/$f" || fail "$f differs between the in-process and the hosted run" || return 1
  done
  n=$(wc -l <"$d/hosted/frames.log")
  local ticks
  ticks=$(($(tail -1 "$d/hosted/trace.csv" | cut -d, -f1) + 1))
  wait_lines "$d/capture.log" $((n + ticks + 1)) 60
  kill "$cd_pid"
  wait "$cd_pid" 2>/dev/null
  local syncs
  syncs=$(awk -v id="$SYNC_ID" 'index($3, id "#") == 1' "$d/capture.log" | wc -l)
  [ "$syncs" -eq "$ticks" ] || fail "$syncs SYNC frames on vcan0 for $ticks ticks" || return 1
  frames_of "$d/capture.log" | grep -v "^$SYNC_ID#" >"$d/capture.frames"
  frames_of "$d/hosted/frames.log" >"$d/log.frames"
  cmp -s "$d/capture.frames" "$d/log.frames" || fail "vcan0 capture differs from frames.log" || return 1
  verify hosted_equal "$d/hosted" || return 1
  echo "$(basename "$REFERENCE"): $ticks ticks, $n frames; frames.log, trace.csv and metrics.json byte-identical to the in-process run"
  echo "vcan0 carried $syncs SYNC frames (one per tick) and exactly the log's frames, in order"
  echo "time: in-process run $((t1 - t0)) s, hosted run $((t2 - t1)) s"
}

# Bad input on the bus from outside, during a hosted run: each kind is rejected and counted in
# the nodes' diagnostics, and the run completes.
check_bad_input() {
  local d=$OUT/bad_input sim_pid rc name frame duration late
  mkdir -p "$d"
  "$ATTACK" >"$d/frames.txt" || fail "attack_frames failed" || return 1
  # The frames must all reach a running simulator. In user-mode Linux on a loaded machine one
  # cansend can take a second, so when the run ended before the last frame went out the check
  # proves nothing: it is run again, three times longer (not counted as a pass or a failure).
  for duration in 16 48 144; do
    rm -rf "$d/run"
    timeout 600 "$SIM" -s "$V5" --duration "$duration" --realtime 1 -o "$d/run" --can vcan0 --hosted \
      --spawn "$NODE" 2>"$d/sim.err" &
    sim_pid=$!
    wait_for "$d/sim.err" " 10%)" 120 || { kill "$sim_pid"; fail "the run did not get going"; return 1; }
    while read -r name frame; do
      cansend vcan0 "$frame" || { kill "$sim_pid"; fail "cansend $name failed"; return 1; }
      sleep 0.05
    done <"$d/frames.txt"
    # A flood: 3000 frames of random extended identifiers and lengths, as fast as cangen goes.
    timeout 60 cangen vcan0 -e -g 0 -n 3000 -I r -L r -D r
    late=0
    kill -0 "$sim_pid" 2>/dev/null || late=1
    wait "$sim_pid"
    rc=$?
    [ "$late" -eq 0 ] && break
    echo "the ${duration} s run ended before the last frame was sent: again, longer"
  done
  [ "$late" -eq 0 ] || fail "even the ${duration} s run ended before the frames were sent" || return 1
  [ "$rc" -eq 0 ] || fail "swarm_sim exit $rc: $(tail -3 "$d/sim.err")" || return 1
  echo "sent with cansend to a ${duration} s run: $(cut -d' ' -f1 "$d/frames.txt" | tr '\n' ' ')and 3000 random frames (cangen)"
  verify bad_input "$d/run" $(($(wc -l <"$d/frames.txt") + 3000))
}

# A node killed mid-run: the simulator stops with an error naming it; the logs so far are kept.
check_node_killed() {
  local d=$OUT/node_killed sim_pid rc pid
  mkdir -p "$d"
  timeout 300 "$SIM" -s "$V5" --duration 30 --realtime 2 -o "$d/run" --can vcan0 --hosted \
    --spawn "$NODE" 2>"$d/sim.err" &
  sim_pid=$!
  wait_for "$d/sim.err" " 10%)" 120 || { kill "$sim_pid"; fail "the run did not get going"; return 1; }
  pid=$(node_pid "$d/run/node_3.log")
  [ -n "$pid" ] || { kill "$sim_pid"; fail "no pid for node 3"; return 1; }
  kill -9 "$pid"
  local t0=$SECONDS
  wait "$sim_pid"
  rc=$?
  local took=$((SECONDS - t0))
  [ "$rc" -eq 6 ] || fail "swarm_sim exit $rc, expected 6: $(tail -3 "$d/sim.err")" || return 1
  grep -qE "node 3 \(pid $pid\) was killed by signal 9 \(SIGKILL\) at tick [0-9]+" "$d/sim.err" ||
    fail "no clear error naming node 3: $(tail -2 "$d/sim.err")" || return 1
  [ "$took" -le 10 ] || fail "took $took s to stop" || return 1
  verify node_killed "$d/run" 3 || return 1
  echo "swarm_sim exited 6 within $took s of the kill"
}

# A hosted run of v_flight_5 with --allow-node-loss for DURATION s, node NODE_ID killed with
# kill -9 once it is 10 % in: the run must complete and note the loss. Outputs in DIR/run.
run_killing_node() {
  local d=$1 node=$2 duration=$3 sim_pid rc pid
  mkdir -p "$d"
  timeout 300 "$SIM" -s "$V5" --duration "$duration" --realtime 2 -o "$d/run" --can vcan0 \
    --hosted --spawn "$NODE" --allow-node-loss 2>"$d/sim.err" &
  sim_pid=$!
  wait_for "$d/sim.err" " 10%)" 120 || { kill "$sim_pid"; fail "the run did not get going"; return 1; }
  pid=$(node_pid "$d/run/node_$node.log")
  [ -n "$pid" ] || { kill "$sim_pid"; fail "no pid for node $node"; return 1; }
  kill -9 "$pid"
  wait "$sim_pid"
  rc=$?
  [ "$rc" -eq 0 ] || fail "swarm_sim exit $rc: $(tail -3 "$d/sim.err")" || return 1
  grep -q "node $node (pid $pid) was killed by signal 9 (SIGKILL) at tick [0-9]*; continuing without it" "$d/sim.err" ||
    fail "no note of the loss: $(grep node "$d/sim.err" | tail -2)" || return 1
}

# With --allow-node-loss the swarm flies on; the others mark the lost node offline after the
# heartbeat timeout (3 s).
check_node_loss_allowed() {
  run_killing_node "$OUT/node_loss_allowed" 5 12 || return 1
  verify node_loss "$OUT/node_loss_allowed/run" 5
}

# kill -9 of the leader's process (issue 11): the survivors elect agent 2 within the heartbeat
# timeout (3 s) plus 0.2 s and re-form the V around it (verify.py leader_loss reads trace.csv,
# whose slot errors are measured around the acting leader, and metrics.json).
check_leader_killed() {
  run_killing_node "$OUT/leader_killed" 1 40 || return 1
  verify leader_loss "$OUT/leader_killed/run"
}

# SIGINT during a mirror run and during a hosted run: the run ends at a tick boundary with
# whole outputs that say so, exit 130, in both modes as in-process; the hosted nodes are told
# to stop and write their diagnostics.
check_interrupt() {
  local d=$OUT/interrupt sim_pid rc mode
  mkdir -p "$d"
  for mode in mirror hosted; do
    local extra=()
    [ "$mode" = hosted ] && extra=(--hosted --spawn "$NODE")
    timeout 300 "$SIM" -s "$V5" --duration 60 --realtime 2 -o "$d/$mode" --can vcan0 \
      "${extra[@]}" 2>"$d/$mode.err" &
    sim_pid=$!
    wait_for "$d/$mode.err" " 10%)" 120 || { kill "$sim_pid"; fail "$mode: the run did not get going"; return 1; }
    kill -INT "$sim_pid"
    wait "$sim_pid"
    rc=$?
    [ "$rc" -eq 130 ] || fail "$mode: swarm_sim exit $rc after SIGINT, expected 130: $(tail -3 "$d/$mode.err")" || return 1
    verify interrupted "$d/$mode" "$mode" || return 1
  done
}

# Issue 12: a keyed swarm as hosted nodes. Its secured frames are CAN FD, so its swarm bus is
# vcan2 (MTU 72); a classic interface is refused at the start. The run gives the keyed
# in-process run's bytes; candump sees the FD frames and swarm_decode --key marks every one
# authentic; the key is in no output.
check_secured_hosted() {
  local d=$OUT/secured_hosted cd_pid n rc fd_frames ticks
  mkdir -p "$d"
  timeout 60 "$SIM" -s "$SEC5" --duration 1 -o "$d/classic_iface" --can vcan0 --hosted -q 2>"$d/classic_iface.err"
  rc=$?
  [ "$rc" -eq 5 ] || fail "keyed scenario on classic vcan0: exit $rc, expected 5" || return 1
  grep -q "the scenario has a swarm key (\[security\] key_file), so its frames are CAN FD: vcan0: CAN FD needed" "$d/classic_iface.err" ||
    fail "no clear message: $(cat "$d/classic_iface.err")" || return 1
  echo "keyed scenario on the classic vcan0: exit 5, $(head -1 "$d/classic_iface.err")"
  timeout 300 "$SIM" -s "$SEC5" -o "$d/in_process" -q || fail "in-process keyed run: exit $?" || return 1
  cd_pid=$(start_candump vcan2 "$d/capture.log")
  timeout 900 "$SIM" -s "$SEC5" -o "$d/hosted" --can vcan2 --hosted --spawn "$NODE" -q ||
    fail "keyed hosted run: exit $? ($(tail -3 "$d/hosted/hosted.json" 2>/dev/null))" || return 1
  for f in frames.log trace.csv metrics.json; do
    cmp "$d/in_process/$f" "$d/hosted/$f" || fail "$f differs between the keyed in-process and hosted runs" || return 1
  done
  n=$(wc -l <"$d/hosted/frames.log")
  ticks=$(($(tail -1 "$d/hosted/trace.csv" | cut -d, -f1) + 1))
  wait_lines "$d/capture.log" $((n + ticks + 1)) 60
  kill "$cd_pid"
  wait "$cd_pid" 2>/dev/null
  frames_of "$d/capture.log" | grep -v "^$SYNC_ID#" >"$d/capture.frames"
  frames_of "$d/hosted/frames.log" >"$d/log.frames"
  # candump prints the FD flags the kernel hands over (5: BRS and, on newer kernels, FDF),
  # frames.log the BRS flag: compare identifiers and data, and require BRS on every frame.
  sed 's/##[0-9A-F]/##/' "$d/capture.frames" >"$d/capture.unflagged"
  sed 's/##[0-9A-F]/##/' "$d/log.frames" >"$d/log.unflagged"
  cmp -s "$d/capture.unflagged" "$d/log.unflagged" ||
    fail "vcan2 capture ($(wc -l <"$d/capture.frames")) differs from frames.log ($n)" || return 1
  [ "$(grep -c '##[02468ACE]' "$d/capture.frames")" -eq 0 ] || fail "CAN FD frames without BRS on vcan2" || return 1
  fd_frames=$(grep -c '##' "$d/capture.frames")
  [ "$fd_frames" -eq "$n" ] || fail "$fd_frames of the $n frames on vcan2 are CAN FD" || return 1
  awk '$3 !~ /^7FF#/' "$d/capture.log" >"$d/capture.swarm.log"
  # swarm_decode takes each frame's tick from the latest Sync before it (the lockstep tick),
  # not from candump's wall-clock timestamps, so load cannot push a genuine frame out of the
  # window.
  timeout 120 "$DECODE" --key "$KEY" --summary "$d/capture.swarm.log" >"$d/decoded.txt" 2>"$d/decode_summary.txt" ||
    fail "swarm_decode --key: exit $?" || return 1
  grep -q "auth authentic: $n\$" "$d/decode_summary.txt" ||
    fail "swarm_decode --key did not mark all $n frames authentic: $(grep auth "$d/decode_summary.txt" | tr '\n' ' ')" || return 1
  [ "$(grep -c ' auth ' "$d/decode_summary.txt")" -eq 1 ] ||
    fail "other verdicts: $(grep ' auth ' "$d/decode_summary.txt" | tr '\n' ' ')" || return 1
  local hex
  hex=$(tr -d '\n' <"$KEY")
  if grep -rqi "$hex" "$d/hosted" "$d/capture.log"; then fail "the key is in an output of the hosted run"; return 1; fi
  verify secured_hosted "$d/hosted" || return 1
  echo "$(basename "$SEC5") as 5 keyed swarm_node processes on vcan2: $ticks ticks, $n frames; frames.log, trace.csv and metrics.json byte-identical to the keyed in-process run"
  echo "candump -L vcan2: the log's $n frames in order, all CAN FD; swarm_decode --key: $(grep 'auth authentic' "$d/decode_summary.txt" | tr -s ' ')"
  echo "the key is in no output file of the run, nor in the capture"
}

# Issue 12's attacks on vcan against keyed hosted nodes, sent by can-utils during a hosted run
# (--realtime 1, 20 s, 1000 ticks):
#
#   blind forgeries  ReshapeCommands, SlotAssignment tables and leader claims, all in the
#                    leader's name (so node 1 hears its own ID from someone else): a candump -L
#                    log built offline (attack_frames --candump-log), sent by `canplayer -I`
#                    once the run is 10 % in
#   pre-emption      every AgentPose of the leader heard in ticks 450..650, forged with the
#                    next counter and freshness value: `candump -L | preempt_filter | canplayer
#                    -t` (the forgery copies the frame just heard and must beat the next one,
#                    100 ms later, which one cansend per frame, 0.2 to 1 s in user-mode Linux,
#                    cannot; the filter writes candump -L lines, canplayer sends them)
#   replay           the leader's first AgentPose after tick 100, cut from the live candump -L
#                    capture of the run, sent again twice with `cansend` after the blind ones
#                    (some 200 ticks after it was recorded)
#
# Every attack frame is taken in by the simulator and rejected and counted by reason in each
# node's security counters; the counts are on the bus (every node's authentic Heartbeat
# "Rejected", node 1's ID-conflict health bit), swarm_decode --key marks every attack frame of
# the capture unauthentic and every other frame authentic, and the swarm's trace equals the
# unattacked keyed run's. The same attacks as classic frames against the unkeyed swarm
# (v_flight_5, the same swarm without the key) move it: the check can fail.
attack_run() {
  local mode=$1 iface=$2 scen=$3 m=$4 cd_pid pre_pid sim_pid rc replay
  mkdir -p "$m"
  "$ATTACK" attacks "$mode" >"$m/blind.txt" || fail "attack_frames attacks $mode" || return 1
  "$ATTACK" attacks "$mode" --candump-log "$iface" >"$m/blind.log" || fail "attack_frames --candump-log" || return 1
  cd_pid=$(start_candump "$iface" "$m/capture.log")
  (timeout 300 stdbuf -oL candump -L "$iface" | timeout 300 "$PREEMPT" 450 650 2>"$m/preempt.err" |
    tee "$m/preempt.log" | timeout 300 canplayer -t) &
  pre_pid=$!
  timeout 600 "$SIM" -s "$scen" --duration 20 --realtime 1 -o "$m/run" --can "$iface" --hosted \
    --spawn "$NODE" 2>"$m/sim.err" &
  sim_pid=$!
  wait_for "$m/sim.err" " 10%)" 120 || { kill "$sim_pid"; fail "$mode: the run did not get going"; return 1; }
  timeout 60 canplayer -I "$m/blind.log" || { kill "$sim_pid"; fail "$mode: canplayer -I blind.log: exit $?"; return 1; }
  # The leader's AgentPose (identifier 0C800001) after the 100th SYNC, as candump recorded it;
  # cansend takes CAN FD flags 1 (BRS), candump prints what the kernel hands over (5: BRS, FDF).
  replay=$(awk -v sync="$SYNC_ID#" 'index($3, sync) == 1 { ++n } n >= 100 && index($3, "0C800001#") == 1 { print $3; exit }' \
    "$m/capture.log" | sed 's/##[0-9A-F]/##1/')
  [ -n "$replay" ] || { kill "$sim_pid"; fail "$mode: no leader AgentPose after tick 100 in the capture"; return 1; }
  echo "$replay" >"$m/replay.txt"
  cansend "$iface" "$replay" && cansend "$iface" "$replay" || { kill "$sim_pid"; fail "$mode: cansend"; return 1; }
  kill -0 "$sim_pid" 2>/dev/null || fail "$mode: the run ended before the replay was sent (a machine this loaded cannot run the check)" || return 1
  wait "$sim_pid"
  rc=$?
  wait "$pre_pid"
  cat "$m/preempt.err"
  wait_lines "$m/capture.log" "$(($(wc -l <"$m/run/frames.log") + 1000 + 1))" 30
  kill "$cd_pid"
  wait "$cd_pid" 2>/dev/null
  awk '$3 !~ /^7FF#/' "$m/capture.log" >"$m/capture.swarm.log"
  awk -v preempt="$(wc -l <"$m/preempt.log")" '{ split($1, k, "_"); ++n[k[1]] }
    END { printf "{\"reshape\": %d, \"slots\": %d, \"claim\": %d, \"preempt\": %d, \"replay\": 2}\n",
          n["reshape"], n["slots"], n["claim"], preempt }' "$m/blind.txt" >"$m/sent.json"
  echo "$mode run on $iface: swarm_sim exit $rc; sent $(cat "$m/sent.json")"
  # exit 7 (a safety bound broken) is what an attack on the unkeyed swarm may well do
  if [ "$mode" = secured ] || [ "$rc" -ne 7 ]; then
    [ "$rc" -eq 0 ] || fail "$mode: swarm_sim exit $rc: $(tail -3 "$m/sim.err")" || return 1
  fi
}

check_secured_attacks() {
  local d=$OUT/secured_attacks
  mkdir -p "$d"
  timeout 300 "$SIM" -s "$SEC5" --duration 20 -o "$d/keyed_base" -q || fail "in-process keyed run: exit $?" || return 1
  timeout 300 "$SIM" -s "$V5" --duration 20 -o "$d/classic_base" -q || fail "in-process classic run: exit $?" || return 1
  attack_run secured vcan2 "$SEC5" "$d/secured" || return 1
  timeout 120 "$DECODE" --key "$KEY" --json "$d/secured/capture.swarm.log" >"$d/secured/decoded.jsonl" ||
    fail "swarm_decode --key: exit $?" || return 1
  attack_run classic vcan0 "$V5" "$d/classic" || return 1
  verify secured_attacks "$d/secured" "$d/keyed_base" "$d/classic" "$d/classic_base"
}

ALL=(port cli mirror hosted_equal bad_input node_killed node_loss_allowed leader_killed interrupt
  secured_hosted secured_attacks)
[ $# -gt 0 ] && ALL=("$@")
for c in "${ALL[@]}"; do
  rm -rf "${OUT:?}/$c" "$OUT/verdicts/$c" "$OUT/$c.log"
done
for c in "${ALL[@]}"; do
  note "check $c"
  start=$SECONDS
  if "check_$c" >"$OUT/$c.log" 2>&1; then
    { echo PASS; cat "$OUT/$c.log"; } >"$OUT/verdicts/$c"
  else
    { echo FAIL; tail -n 30 "$OUT/$c.log"; } >"$OUT/verdicts/$c"
  fi
  note "check $c: $(head -1 "$OUT/verdicts/$c") in $((SECONDS - start)) s"
done
exit 0

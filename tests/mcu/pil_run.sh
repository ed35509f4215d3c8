#!/usr/bin/env bash
# Processor-in-the-loop run (docs/MCU.md): record agents of a scenario on the host, replay each
# trace in the Cortex-M image under QEMU (semihosting file I/O, -icount shift=0), and compare
# the image's outputs with the recorded ones bit for bit.
#
#   pil_run.sh --record swarm_pil_record --check swarm_pil_check --qemu qemu-system-arm \
#              --machine mps2-an386 --elf swarm_fw_pil.elf --scenario S.toml --agents "1 4" \
#              --work DIR [--name PREFIX] [--swarm-size N] [--require-modes a,b,c]
#              [--require-modes-of "1 4"] [--timeout S] [--key-file KEY --provision P]
#
# With --key-file the run is keyed (issue 12): the scenario is flown with that swarm key
# (WORK/keyed_<scenario>.toml: the scenario with [security] key_file added, so the traces hold
# the secured CAN FD frames), and the image replaying them is a copy of --elf whose key slot
# P (tools/provision_key.py) provisioned with the key, so it seals and opens them
# (--provision none: the image as built, its slot empty: it flies classic frames and differs).
#
# Writes DIR/PREFIX_agentN.{trace,result,log}. Exit status 0 when every agent's outputs are
# identical (and, with --require-modes, its trace went through those modes: every agent's, or
# only those of --require-modes-of), 1 otherwise.
set -uo pipefail

record="" check="" qemu="" machine="" elf="" scenario="" agents="" work="" name="pil"
swarm_size="" modes="" modes_of="" timeout_s=300 key_file="" provision=""
while [ $# -gt 0 ]; do
  case "$1" in
    --record) record=$2 ;;
    --check) check=$2 ;;
    --qemu) qemu=$2 ;;
    --machine) machine=$2 ;;
    --elf) elf=$2 ;;
    --scenario) scenario=$2 ;;
    --agents) agents=$2 ;;
    --work) work=$2 ;;
    --name) name=$2 ;;
    --swarm-size) swarm_size=$2 ;;
    --require-modes) modes=$2 ;;
    --require-modes-of) modes_of=$2 ;;
    --timeout) timeout_s=$2 ;;
    --key-file) key_file=$2 ;;
    --provision) provision=$2 ;;
    *)
      echo "pil_run: unknown argument $1" >&2
      exit 2
      ;;
  esac
  shift 2
done
for v in record check qemu machine elf scenario agents work; do
  if [ -z "${!v}" ]; then
    echo "pil_run: --$v is required" >&2
    exit 2
  fi
done
if [ ! -f "$elf" ]; then
  echo "pil_run: no image at $elf (the host build makes it: cmake --build BUILD)" >&2
  exit 1
fi
mkdir -p "$work" || exit 1
work=$(cd "$work" && pwd)
case "$work" in *" "*)
  echo "pil_run: the work directory must not contain spaces (semihosting command line): $work" >&2
  exit 2
  ;;
esac

if [ -n "$key_file" ]; then
  [ -n "$provision" ] || { echo "pil_run: --key-file needs --provision" >&2; exit 2; }
  keyed="$work/keyed_$(basename "$scenario")"
  grep -q '^\[security\]' "$scenario" && { echo "pil_run: $scenario already has [security]" >&2; exit 2; }
  { cat "$scenario"; printf '\n[security]\nkey_file = "%s"\n' "$(cd "$(dirname "$key_file")" && pwd)/$(basename "$key_file")"; } >"$keyed"
  scenario=$keyed
  if [ "$provision" = none ]; then  # the keyed traces on the image as built: an empty slot
    echo "== keyed: $scenario, image $elf (key slot NOT provisioned)"
  else
    /usr/bin/python3 "$provision" --key "$key_file" --output "$work/keyed_$(basename "$elf")" "$elf" || {
      echo "pil_run: provisioning the key slot failed" >&2
      exit 1
    }
    elf="$work/keyed_$(basename "$elf")"
    echo "== keyed: $scenario, image $elf (key slot provisioned)"
  fi
fi
rec_args=(--scenario "$scenario" --out "$work/${name}_agent{agent}.trace")
for a in $agents; do rec_args+=(--agent "$a"); done
[ -n "$swarm_size" ] && rec_args+=(--agents "$swarm_size")
echo "== record: $record ${rec_args[*]}"
"$record" "${rec_args[@]}" || {
  echo "pil_run: recording failed" >&2
  exit 1
}

failed=0
for a in $agents; do
  trace="$work/${name}_agent$a.trace"
  result="$work/${name}_agent$a.result"
  log="$work/${name}_agent$a.log"
  rm -f "$result"
  echo "== agent $a: $qemu -M $machine ... -icount shift=0 -kernel $elf"
  start=$(date +%s%N)
  timeout "$timeout_s" "$qemu" -M "$machine" -display none -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=0 \
    -kernel "$elf" -append "$trace $result" </dev/null >"$log" 2>&1
  rc=$?
  end=$(date +%s%N)
  cat "$log"
  ms=$(((end - start) / 1000000))
  printf 'qemu exit %d after %d.%03d s\n' "$rc" $((ms / 1000)) $((ms % 1000))
  if [ "$rc" -eq 124 ]; then
    echo "pil_run: agent $a: QEMU timed out after $timeout_s s" >&2
    failed=1
    continue
  fi
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 1 ]; then
    echo "pil_run: agent $a: the image failed (exit $rc; 2 usage, 3 bad trace, 4 unsupported, 5 write, 70 fault)" >&2
    failed=1
    continue
  fi
  cmp_args=(compare "$trace" "$result")
  if [ -n "$modes" ] && { [ -z "$modes_of" ] || [[ " $modes_of " == *" $a "* ]]; }; then
    cmp_args+=(--require-modes "$modes")
  fi
  "$check" "${cmp_args[@]}" || failed=1
  [ "$rc" -eq 1 ] && failed=1
done
exit "$failed"

#!/usr/bin/env bash
# mcu.step_budget / mcu.step_budget_max: instructions per controller step, counted under QEMU
# with -icount shift=0 (deterministic: one instruction per virtual nanosecond), worst case over
# a whole scenario, against 20 % of the control period on a 168 MHz Cortex-M4 at an assumed
# CPI. The runs are processor-in-the-loop runs (pil_run.sh), so their outputs are also checked
# bit for bit against the simulation. Writes the distribution report (Markdown) to --report.
#
#   step_budget.sh --record R --check C --qemu Q --machine M --elf E --scenario S.toml \
#       --agents "1 2 3 4 5" [--swarm-size N] --work DIR --report FILE \
#       --core-hz 168e6 --cpi 1.5 --fraction 0.2 --title TEXT [--timeout S] \
#       [--target 0.1] [--max-instructions N] [--key-file KEY --provision P]
# (--key-file: the keyed run, pil_run.sh)
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
pass=() check="" work="" report="" core_hz="" cpi="" fraction="" title="Step budget" name="budget"
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --check) check=$2; pass+=("$1" "$2") ;;
    --work) work=$2 ;;
    --report) report=$2 ;;
    --core-hz) core_hz=$2 ;;
    --cpi) cpi=$2 ;;
    --fraction) fraction=$2 ;;
    --title) title=$2 ;;
    --name) name=$2 ;;
    --target | --max-instructions) extra+=("$1" "$2") ;;
    *) pass+=("$1" "$2") ;;
  esac
  shift 2
done
for v in check work report core_hz cpi fraction; do
  if [ -z "${!v}" ]; then
    echo "step_budget: --${v//_/-} is required" >&2
    exit 2
  fi
done

rm -rf "$work"
bash "$here/pil_run.sh" "${pass[@]}" --work "$work" --name "$name"
identical=$?

mkdir -p "$(dirname "$report")"
"$check" budget --core-hz "$core_hz" --cpi "$cpi" --fraction "$fraction" --title "$title" \
  "${extra[@]}" --report "$report" "$work/${name}"_agent*.result
within=$?
echo "report: $report"
if [ "$identical" -ne 0 ]; then
  echo "step_budget: FAILED: the image's outputs differ from the simulation (see above)" >&2
  exit 1
fi
exit "$within"

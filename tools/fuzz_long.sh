#!/usr/bin/env bash
# fuzz_long: a long run of a fuzz harness (tests/fuzz), by hand; the CTest run is 30000
# executions, this one runs for SECONDS (default 3600) and records the numbers in
# docs/FUZZING.md (the generated table) with the commit they were measured on.
#
#   tools/fuzz_long.sh [--seconds S] [--harness candump|frame_security|scenario] [--update-doc]
#
# Needs the default build (cmake --build --preset default builds the harnesses with clang).
# Its corpus grows in build/default/tests/fuzz/long-<harness>/corpus (kept between runs: a
# second run starts where the first ended); crashes go to that folder as crash-*.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
seconds=3600
harness=candump
update_doc=0
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --harness) harness=$2; shift 2 ;;
    --update-doc) update_doc=1; shift ;;
    -h | --help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "fuzz_long: unknown option $1" >&2; exit 2 ;;
  esac
done
fuzzer=$ROOT/build/default/tests/fuzz/harness/${harness}_fuzz
seeds=$ROOT/tests/fuzz/corpus/$harness
# The scenario harness is seeded from the shipped scenarios (tests/fuzz/CMakeLists.txt).
[ "$harness" = scenario ] && seeds=$ROOT/scenarios
work=$ROOT/build/default/tests/fuzz/long-$harness
[ -x "$fuzzer" ] || { echo "fuzz_long: $fuzzer not built" >&2; exit 2; }
mkdir -p "$work/corpus"
log=$work/run.log
start=$(date +%s)
"$fuzzer" -artifact_prefix="$work/" -max_len=8192 -print_final_stats=1 \
  -max_total_time="$seconds" "$work/corpus" "$seeds" >"$log" 2>&1
rc=$?
took=$(($(date +%s) - start))
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | awk '{print $2}')
corpus=$(find "$work/corpus" -type f | wc -l)
crashes=$(find "$work" -maxdepth 1 \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \
  -o -name 'oom-*' \) | wc -l)
commit=$(git rev-parse --short=12 HEAD)
# The table's own rows are not a change of what was fuzzed.
git diff --quiet HEAD -- . ':!docs/FUZZING.md' 2>/dev/null || commit="$commit (with local changes)"
row="| $harness | $commit | $(date -u +%Y-%m-%d) | $(printf '%.2f' "$(echo "$took / 3600" | bc -l)") | ${execs:-?} | ${rate:-?} | ${cov:-?} | $corpus | $crashes (exit $rc) |"
echo "$row"
if [ "$update_doc" -eq 1 ]; then
  /usr/bin/python3 - "$ROOT/docs/FUZZING.md" "$row" <<'PY'
import sys
doc, row = sys.argv[1], sys.argv[2]
text = open(doc).read()
begin = "<!-- BEGIN GENERATED: tools/fuzz_long.sh -->\n"
end = "<!-- END GENERATED -->"
a = text.index(begin) + len(begin)
b = text.index(end, a)
header = ("| harness | commit | date | hours | executions | per second | coverage (edges) | "
          "corpus | findings |\n|---|---|---|---|---|---|---|---|---|\n")
rows = [l for l in text[a:b].splitlines() if l.startswith("| ") and not l.startswith("| harness")]
open(doc, "w").write(text[:a] + header + "\n".join(rows + [row]) + "\n" + text[b:])
print("fuzz_long: added the run to " + doc)
PY
fi
exit "$rc"

#!/usr/bin/env bash
# Runs a libFuzzer harness from a committed seed corpus without writing into it:
#   run_fuzz.sh FUZZER SEED_CORPUS WORK_DIR [libFuzzer options...]
# New inputs go to WORK_DIR/corpus (emptied first), a crashing input to WORK_DIR/crash-*;
# exit status 0 when the run found nothing, libFuzzer's otherwise.
set -u
fuzzer=${1:?fuzzer}
seeds=${2:?seed corpus}
work=${3:?work dir}
shift 3
[ -x "$fuzzer" ] || { echo "run_fuzz: $fuzzer was not built (clang, libclang-rt-14-dev: tools/setup.sh)"; exit 2; }
rm -rf "$work"
mkdir -p "$work/corpus"
exec "$fuzzer" -artifact_prefix="$work/" -max_len=8192 -print_final_stats=1 "$@" \
  "$work/corpus" "$seeds"

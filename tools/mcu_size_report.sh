#!/usr/bin/env bash
# Flash and RAM of the Cortex-M4F image (swarm_fw_pil.elf) for several SWARM_MAX_AGENTS, from
# arm-none-eabi-size, with the static RAM of the controller object itself (arm-none-eabi-nm -S
# of its storage), as a Markdown table for docs/PERFORMANCE.md.
#
#   tools/mcu_size_report.sh [--build-root DIR] [--build-type T] [--doc FILE] [N ...]
#                                                                         (default: 8 16 32)
#
# With --doc FILE (docs/PERFORMANCE.md) the table also replaces what stands between
# `<!-- mcu_size begin -->` and `<!-- mcu_size end -->` in FILE, after a line naming the commit.
#
# One cross build per N under DIR (default build/mcu-size), each about a minute on two cores.
# Flash = .text + .data (its load image); RAM = .data + .bss, which includes the fixed stack
# reservation of the linker script (hal/cortex_m/ld/mps2_an386.ld).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
build_root=$ROOT/build/mcu-size
build_type=MinSizeRel
jobs=${SWARM_JOBS:-2}
counts=()
doc=""
while [ $# -gt 0 ]; do
  case "$1" in
    --build-root) build_root=$2; shift 2 ;;
    --build-type) build_type=$2; shift 2 ;;
    --doc) doc=$2; shift 2 ;;
    -h | --help) sed -n '2,15p' "$0"; exit 0 ;;
    *) counts+=("$1"); shift ;;
  esac
done
[ "${#counts[@]}" -gt 0 ] || counts=(8 16 32)

sym_size() {  # ELF, symbol (demangled, end of line) -> decimal size or 0
  local hex
  hex=$(arm-none-eabi-nm -S -C "$1" | awk -v s="$2" '$NF ~ s"$" { print $2; exit }')
  [ -n "$hex" ] && echo $((16#$hex)) || echo 0
}

rows=()
for n in "${counts[@]}"; do
  dir=$build_root/max$n
  echo "mcu_size_report: SWARM_MAX_AGENTS=$n in $dir" >&2
  cmake -S "$ROOT" -B "$dir" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$ROOT/cmake/arm-none-eabi-cortex-m4f.cmake" \
    -DCMAKE_BUILD_TYPE="$build_type" -DSWARM_MAX_AGENTS="$n" >/dev/null
  cmake --build "$dir" --target swarm_fw_pil -j "$jobs" >/dev/null
  elf=$dir/images/swarm_fw_pil.elf
  read -r text data bss < <(arm-none-eabi-size -B "$elf" | awk 'NR == 2 { print $1, $2, $3 }')
  stack=$(arm-none-eabi-size -A "$elf" | awk '$1 == ".stack" { print $2 }')
  controller=$(sym_size "$elf" "controller_storage")
  runner=$(sym_size "$elf" "runner_slot")
  flash=$((text + data))
  ram=$((data + bss))
  rows+=("| $n | $flash | $ram | $stack | $controller | $runner | $((ram - stack - controller - runner)) |")
done

table() {
  cat <<EOF
Cortex-M4F image \`swarm_fw_pil.elf\` ($build_type, arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion)), bytes:

| SWARM_MAX_AGENTS | flash (text + data) | RAM (data + bss) | of which stack | of which AgentController | of which PIL runner | other |
|---:|---:|---:|---:|---:|---:|---:|
EOF
  printf '%s\n' "${rows[@]}"
}
table
if [ -n "$doc" ]; then
  commit=$(git -C "$ROOT" rev-parse --short HEAD)
  # Dirty: a tracked change other than the document being written.
  [ -z "$(git -C "$ROOT" status --porcelain --untracked-files=no -- . ":(exclude)$(realpath --relative-to="$ROOT" "$doc")")" ] ||
    commit="$commit+dirty"
  body="_Written by \`tools/mcu_size_report.sh --doc\` at commit $commit ($(date -u '+%Y-%m-%d'))._

$(table)"
  MCU_SIZE_BODY=$body /usr/bin/python3 - "$doc" <<'PY'
import os, re, sys
path = sys.argv[1]
text = open(path).read()
pattern = re.compile(r"(<!-- mcu_size begin -->\n).*?(<!-- mcu_size end -->)", re.S)
if not pattern.search(text):
    sys.exit(f"mcu_size_report: {path} has no <!-- mcu_size begin/end --> markers")
text = pattern.sub(lambda m: m.group(1) + os.environ["MCU_SIZE_BODY"] + "\n" + m.group(2), text, count=1)
open(path, "w").write(text)
print(f"mcu_size_report: wrote {path}", file=sys.stderr)
PY
fi

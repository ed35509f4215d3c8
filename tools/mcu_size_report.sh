#!/usr/bin/env bash
# Flash and RAM of the Cortex-M4F image (swarm_fw_pil.elf) for several SWARM_MAX_AGENTS, from
# arm-none-eabi-size, with the static RAM of the controller object itself (arm-none-eabi-nm -S
# of its storage), as a Markdown table for docs/PERFORMANCE.md.
#
#   tools/mcu_size_report.sh [--build-root DIR] [--build-type T] [N ...]   (default: 8 16 32)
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
while [ $# -gt 0 ]; do
  case "$1" in
    --build-root) build_root=$2; shift 2 ;;
    --build-type) build_type=$2; shift 2 ;;
    -h | --help) sed -n '2,11p' "$0"; exit 0 ;;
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

cat <<EOF
Cortex-M4F image \`swarm_fw_pil.elf\` ($build_type, arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion)), bytes:

| SWARM_MAX_AGENTS | flash (text + data) | RAM (data + bss) | of which stack | of which AgentController | of which PIL runner | other |
|---:|---:|---:|---:|---:|---:|---:|
EOF
printf '%s\n' "${rows[@]}"

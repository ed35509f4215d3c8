#!/usr/bin/env bash
# mcu.image_fits: the image's flash (.text + .data load image) and RAM (.data + .bss + stack)
# from arm-none-eabi-size fit the reference part; prints them with the controller's own size.
#
#   image_fits.sh SIZE NM IMAGE.elf FLASH_BYTES RAM_BYTES
set -euo pipefail
size_tool=$1 nm_tool=$2 elf=$3 flash_max=$4 ram_max=$5
read -r text data bss _ < <("$size_tool" -B "$elf" | awk 'NR == 2 { print $1, $2, $3 }')
flash=$((text + data))
ram=$((data + bss))
controller_hex=$("$nm_tool" -S -C "$elf" | awk '/controller_storage$/ { print $2 }')
controller=$([ -n "$controller_hex" ] && echo $((16#$controller_hex)) || true)
stack=$("$size_tool" -A "$elf" | awk '$1 == ".stack" { print $2 }')
printf 'image %s\n  flash %d bytes (text %d + data %d) of %d\n  RAM   %d bytes (data %d + bss %d, of which stack %d) of %d\n  AgentController: %d bytes (static)\n' \
  "$elf" "$flash" "$text" "$data" "$flash_max" "$ram" "$data" "$bss" "${stack:-0}" "$ram_max" "${controller:-0}"
[ -n "$controller" ] || { echo "image_fits: controller_storage not found in the symbol table" >&2; exit 1; }
if [ "$flash" -gt "$flash_max" ] || [ "$ram" -gt "$ram_max" ]; then
  echo "image_fits: FAILED: the image does not fit the part" >&2
  exit 1
fi
echo "image_fits: fits"

#!/usr/bin/env bash
# Installs every Debian 12 package this project needs. Idempotent: when everything is already
# installed it only asks dpkg and returns in well under a second; otherwise it needs root,
# runs `apt-get update` once and installs what is missing.
#
#   bash tools/setup.sh
#
# Nothing outside Debian's archive is used: the machines reach no other package source.
set -euo pipefail

# One package per line, grouped by what needs it. Add new needs here, nowhere else.
PACKAGES=(
  # host build
  build-essential cmake ninja-build git
  # libraries (header-only or static) for host code and tests
  libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  # independent CAN log / DBC readers and plots, for Debian's /usr/bin/python3
  python3 python3-can python3-canmatrix python3-matplotlib python3-numpy
  # formatting (lint.clang_format)
  clang-format
  # fuzz tests (tests/fuzz): clang with libFuzzer and the sanitizer runtimes
  clang libclang-rt-14-dev
  # Cortex-M4F cross build and emulator
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
  # SocketCAN inside user-mode Linux
  user-mode-linux kmod can-utils iproute2
  # run videos (swarm_replay.py: MP4/GIF through ffmpeg, ffprobe in the test) and the replay
  # page's test in headless Chromium driven by WebDriver
  ffmpeg chromium chromium-driver python3-selenium python3-pil
  # campaign tool: statistics cross-check (scipy), the one-node Slurm cluster of its test
  python3-scipy slurm-wlm munge
)

log() { printf 'setup: %s\n' "$*"; }
die() {
  printf 'setup: error: %s\n' "$*" >&2
  exit 1
}

command -v dpkg-query >/dev/null 2>&1 || die "dpkg-query not found: this script is for Debian 12"

# Packages whose dpkg status is not "installed" (unknown packages print nothing).
missing_packages() {
  local installed
  installed=$(dpkg-query -W -f='${Package} ${db:Status-Status}\n' "${PACKAGES[@]}" 2>/dev/null |
    awk '$2 == "installed" { print $1 }' || true)
  local p
  for p in "${PACKAGES[@]}"; do
    grep -qxF -- "$p" <<<"$installed" || printf '%s\n' "$p"
  done
}

# Packages among the arguments for which apt knows no installation candidate.
without_candidate() {
  local p cand
  for p in "$@"; do
    cand=$(apt-cache policy -- "$p" 2>/dev/null | awk '/Candidate:/ { print $2; exit }')
    if [ -z "$cand" ] || [ "$cand" = "(none)" ]; then printf '%s\n' "$p"; fi
  done
}

mapfile -t missing < <(missing_packages)
if [ "${#missing[@]}" -eq 0 ]; then
  log "all ${#PACKAGES[@]} packages present"
  exit 0
fi

log "missing: ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  die "installing packages needs root (run: sudo bash $0, or as root: bash $0)"
fi

export DEBIAN_FRONTEND=noninteractive
# Other processes on the machine may hold the dpkg lock for a while: wait for it.
APT_OPTS=(-o DPkg::Lock::Timeout=600 -o Acquire::Retries=3)

log "apt-get update"
apt-get "${APT_OPTS[@]}" update -q || die "apt-get update failed"

mapfile -t unknown < <(without_candidate "${missing[@]}")
if [ "${#unknown[@]}" -gt 0 ]; then
  die "no installation candidate in the configured archive for: ${unknown[*]} (apt-cache policy NAME)"
fi

log "apt-get install ${missing[*]}"
apt-get "${APT_OPTS[@]}" install -y -q --no-install-recommends "${missing[@]}" ||
  die "apt-get install failed"

mapfile -t still < <(missing_packages)
[ "${#still[@]}" -eq 0 ] || die "still not installed after apt-get install: ${still[*]}"

# The tools the build actually calls.
for tool in cmake ninja g++ git clang-format clang++ arm-none-eabi-g++ arm-none-eabi-nm arm-none-eabi-size \
  qemu-system-arm linux.uml candump ffmpeg ffprobe chromium chromedriver; do
  command -v "$tool" >/dev/null 2>&1 || die "$tool not on PATH after installation"
done
/usr/bin/python3 -c 'import can, canmatrix, matplotlib, numpy, selenium' ||
  die "python modules can/canmatrix/matplotlib/numpy/selenium not importable by /usr/bin/python3"

log "installed ${#missing[@]} package(s); all ${#PACKAGES[@]} present"

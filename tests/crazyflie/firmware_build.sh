#!/usr/bin/env bash
# The Crazyflie app (firmware/crazyflie) built into the real firmware with an exported policy.
# Unpacks the firmware snapshot (GPL-3.0, kept out of the repository) into the work folder once
# and makes it a git repository (the firmware's version script asks git), then builds cf2.elf
# twice in one out-of-tree folder: with a controller that does nothing (tests/crazyflie/baseline)
# and with the app, so that the second build is incremental. Checks the app's firmware against
# the STM32F405's budgets (flash: 1 MiB less the bootloader's 16 KiB; SRAM 128 KiB; CCM 64 KiB)
# and the controller's stack against the stabilizer task's, and prints what the app adds.
#   firmware_build.sh --app DIR --policy HEADER --snapshot-dir DIR --work DIR
# NASRL_CRAZYFLIE_FIRMWARE=DIR builds against that firmware checkout instead of the snapshot;
# NASRL_FIRMWARE_JOBS is make's -j (default: the number of cores).
# Exit status: 0 built within the budgets, 1 failed, 77 skipped (no firmware, no cross compiler).
set -euo pipefail
while [[ $# -gt 0 ]]; do
  case $1 in
    --app) app_source=$2; shift 2 ;;
    --policy) policy=$2; shift 2 ;;
    --snapshot-dir) snapshot_dir=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    *) echo "firmware_build.sh: unknown argument $1" >&2; exit 1 ;;
  esac
done
here=$(cd "$(dirname "$0")" && pwd)
jobs=${NASRL_FIRMWARE_JOBS:-$(nproc)}
flash_budget=$(((1024 - 16) * 1024))
sram_budget=$((128 * 1024))
ccm_budget=$((64 * 1024))
stack_budget=$((3 * 150 * 4))  # STABILIZER_TASK_STACKSIZE: 3 * 150 words (src/config/config.h)

skip() {
  echo "skipped: $*"
  exit 77
}
for tool in arm-none-eabi-gcc arm-none-eabi-size python3 git; do
  command -v "$tool" > /dev/null ||
    skip "$tool not found (scripts/bootstrap installs gcc-arm-none-eabi and libnewlib-arm-none-eabi)"
done

mkdir -p "$work"
if [[ -n ${NASRL_CRAZYFLIE_FIRMWARE:-} ]]; then
  firmware=$(cd "$NASRL_CRAZYFLIE_FIRMWARE" && pwd)
else
  snapshots=("$snapshot_dir"/crazyflie-firmware-*.tar.gz)
  [[ -f ${snapshots[0]} ]] ||
    skip "no firmware snapshot in $snapshot_dir. Get the firmware with" \
      "'git clone --recursive --branch 2026.08 https://github.com/bitcraze/crazyflie-firmware'" \
      "and run with NASRL_CRAZYFLIE_FIRMWARE=<that folder>"
  firmware=$work/crazyflie-firmware
  stamp=$work/crazyflie-firmware.unpacked
  if [[ ! -f $stamp || $(cat "$stamp") != "$(basename "${snapshots[0]}")" ]]; then
    echo "unpacking $(basename "${snapshots[0]}") into $work"
    rm -rf "$firmware" "$work/app" "$stamp"
    tar xzf "${snapshots[0]}" -C "$work"
    (cd "$firmware" && git init -q && git add -A &&
      git -c user.name=ci -c user.email=ci@localhost -c core.autocrlf=false commit -qm snapshot) \
      > /dev/null 2>&1
    basename "${snapshots[0]}" > "$stamp"
  fi
fi

# The out-of-tree folder: the firmware writes the app's objects beside its sources, so the
# sources are copied (only when changed: make goes by their times).
app=$work/app
mkdir -p "$app/src" "$app/baseline"
copy() { cmp -s "$1" "$2" || cp "$1" "$2"; }
for file in Makefile app-config; do copy "$app_source/$file" "$app/$file"; done
for file in "$app_source"/src/*; do copy "$file" "$app/src/${file##*/}"; done
for file in "$here"/baseline/*; do copy "$file" "$app/baseline/${file##*/}"; done

# Section sizes of cf2.elf by the memory they live in (addresses in decimal, as size -A prints
# them): flash 0x08000000 (plus the initial values of .data and .ccmdata), SRAM 0x20000000, CCM
# 0x10000000.
memory() {
  arm-none-eabi-size -A "$app/build/cf2.elf" | awk '
    $3 >= 134217728 && $3 < 135266304 {flash += $2}
    $3 >= 536870912 && $3 < 537001984 {sram += $2}
    $3 >= 268435456 && $3 < 268500992 {ccm += $2}
    $1 == ".data" || $1 == ".ccmdata" {flash += $2}
    END {print flash + 0, sram + 0, ccm + 0}'
}

# $1: the folder the top Kbuild builds (its Kbuild file: $2).
build() {
  copy "$2" "$app/Kbuild"
  echo "building cf2.elf with $1/ (make -j$jobs)"
  if ! make -C "$app" -j"$jobs" CRAZYFLIE_BASE="$firmware" POLICY="$policy" \
    CFLAGS_nasrl_controller.o=-fstack-usage CFLAGS_nasrl_observation.o=-fstack-usage \
    > "$work/make_$1.log" 2>&1; then
    tail -n 40 "$work/make_$1.log"
    echo "FAILED: the firmware build with $1/ (log: $work/make_$1.log)"
    exit 1
  fi
}

echo "obj-y += baseline/" > "$work/Kbuild.baseline"
build baseline "$work/Kbuild.baseline"
read -r base_flash base_sram base_ccm < <(memory)
build src "$app_source/Kbuild"
read -r flash sram ccm < <(memory)

# The controller's deepest stack: controllerOutOfTree (the policy inlined or not) and the
# deepest of the functions it calls.
stack=$(cat "$app"/src/*.su | awk -F'\t' '
  $1 ~ /:controllerOutOfTree$/ {own = $2}
  $1 !~ /:controllerOutOfTree/ && $2 > callee {callee = $2}
  END {print own + callee}')

printf '%-28s %10s %10s %10s\n' "cf2.elf (bytes)" flash SRAM CCM
printf '%-28s %10d %10d %10d\n' "trivial controller" "$base_flash" "$base_sram" "$base_ccm"
printf '%-28s %10d %10d %10d\n' "nasrl app, ${policy##*/}" "$flash" "$sram" "$ccm"
printf '%-28s %10d %10d %10d\n' "added by the app" $((flash - base_flash)) $((sram - base_sram)) \
  $((ccm - base_ccm))
printf '%-28s %10d %10d %10d\n' "budget" "$flash_budget" "$sram_budget" "$ccm_budget"
echo "controller stack: $stack bytes at most (the stabilizer task's stack: $stack_budget bytes)"

status=0
((flash <= flash_budget)) || { echo "FAILED: flash $flash > $flash_budget"; status=1; }
((sram <= sram_budget)) || { echo "FAILED: SRAM $sram > $sram_budget"; status=1; }
((ccm <= ccm_budget)) || { echo "FAILED: CCM $ccm > $ccm_budget"; status=1; }
((stack > 0 && stack < stack_budget)) ||
  { echo "FAILED: controller stack $stack, expected 1..$stack_budget bytes"; status=1; }
exit $status

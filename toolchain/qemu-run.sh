#!/usr/bin/env bash
# Runs a firmware image on the emulated Cortex-M7 board (QEMU mps2-an500) with semihosting;
# the image's exit status becomes this script's. CTest runs every firmware test through it.
#
#   toolchain/qemu-run.sh IMAGE.elf                 run, exit with the image's status
#   toolchain/qemu-run.sh --expect-exit N IMAGE.elf succeed only if the image exits with N
#
# SLOWFEAT_QEMU_TIMEOUT (seconds, default 300) turns a hung image into exit status 124.
set -u
expect=""
if [ "${1:-}" = "--expect-exit" ]; then
  expect="$2"
  shift 2
fi
image="${1:?usage: qemu-run.sh [--expect-exit N] IMAGE.elf}"
if [ ! -f "$image" ]; then
  echo "qemu-run.sh: no firmware image at '$image'" >&2
  exit 2
fi
command -v qemu-system-arm >/dev/null || { echo "qemu-run.sh: qemu-system-arm not installed (run tools/setup.sh)" >&2; exit 2; }
timeout "${SLOWFEAT_QEMU_TIMEOUT:-300}" qemu-system-arm -M mps2-an500 -nographic -monitor none -serial null \
  -semihosting-config enable=on,target=native -kernel "$image" </dev/null
status=$?
if [ "$status" = 124 ]; then
  echo "qemu-run.sh: '$image' did not finish within ${SLOWFEAT_QEMU_TIMEOUT:-300} s" >&2
fi
if [ -n "$expect" ]; then
  if [ "$status" = "$expect" ]; then
    echo "qemu-run.sh: exit status $status, as expected"
    exit 0
  fi
  echo "qemu-run.sh: expected exit status $expect, got $status" >&2
  exit 1
fi
exit "$status"

#!/usr/bin/env bash
# The test command: sets up if needed, builds every preset (host, host-asan, cortex-m7,
# host-fuzz, host-tsan) and runs all their tests (the cortex-m7 ones on the emulated board
# under QEMU; host-fuzz builds only the fuzz targets and runs each for 25 s, docs/fuzzing.md;
# host-tsan builds only the threaded tests and runs them under ThreadSanitizer).
#
#   tools/test.sh              everything
#   tools/test.sh host         one preset (host | host-asan | cortex-m7 | host-fuzz | host-tsan)
#
# It says what machine it ran on and how long each step took, first and last (also when a step
# fails), so that a slow or failed run elsewhere can be told apart from a regression.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
timings=()

machine() {
  local cpu isa
  cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n1)
  isa=$(grep -o -w -E 'avx2|fma|avx512f|avx512_vnni|avx512_bf16' /proc/cpuinfo | sort -u | tr '\n' ' ')
  echo "machine: ${cpu:-unknown cpu}; ${isa:-no avx2}; nproc $(nproc), online $(getconf _NPROCESSORS_ONLN);" \
       "load $(cut -d' ' -f1-3 /proc/loadavg)"
}
running=""
step() {  # step NAME COMMAND...: runs it, records its time
  local t0=$(date +%s)
  running=$1
  "${@:2}"
  timings+=("$1 $(( $(date +%s) - t0 )) s")
  running=""
}
summary() {
  local rc=$?
  local what="passed"
  [ "$rc" -eq 0 ] || what="FAILED in ${running:-a step} (exit $rc)"
  local IFS=,
  echo "tools/test.sh: $what after $(( $(date +%s) - start )) s (${timings[*]:-nothing finished})"
  machine
}
trap summary EXIT

machine
step setup tools/setup.sh
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(host host-asan cortex-m7 host-fuzz host-tsan)
jobs=$(nproc)
for preset in "${presets[@]}"; do
  echo "== $preset: configure and build =="
  step "$preset-configure" cmake --preset "$preset" >/dev/null
  step "$preset-build" cmake --build --preset "$preset" --parallel "$jobs"
  echo "== $preset: test =="
  step "$preset-test" ctest --preset "$preset" --parallel "$jobs"
done

#!/usr/bin/env bash
# The test command: sets up if needed, builds every preset (host, host-asan, cortex-m7,
# host-fuzz, host-tsan) and runs all their tests (the cortex-m7 ones on the emulated board
# under QEMU; host-fuzz builds only the fuzz targets and runs each for 25 s, docs/fuzzing.md;
# host-tsan builds only the threaded tests and runs them under ThreadSanitizer).
#
#   tools/test.sh              everything
#   tools/test.sh host         one preset (host | host-asan | cortex-m7 | host-fuzz | host-tsan)
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
tools/setup.sh
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(host host-asan cortex-m7 host-fuzz host-tsan)
jobs=$(nproc)
for preset in "${presets[@]}"; do
  echo "== $preset: configure and build =="
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" --parallel "$jobs"
  echo "== $preset: test =="
  ctest --preset "$preset" --parallel "$jobs"
done
echo "tools/test.sh: all presets passed (${presets[*]}) in $(( $(date +%s) - start )) s"

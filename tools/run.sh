#!/usr/bin/env bash
# The main job: sets up if needed, builds, and runs what the program can do so far.
# Until the quick experiment (SPEC section 7) exists, that is: the firmware self-test on the
# emulated Cortex-M7 board and its memory budget, an episode of each task in the twin (frames,
# strip, GIF), and the Q-network's memory table.
#
#   tools/run.sh [OUT_DIR]     default OUT_DIR: runs/<date>-<time>
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/$(date +%Y%m%d-%H%M%S)}"
tools/setup.sh
mkdir -p "$out"
for preset in host cortex-m7; do
  echo "== build $preset =="
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" --parallel "$(nproc)" >"$out/build-$preset.log" 2>&1 ||
    { echo "run.sh: build of $preset failed, see $out/build-$preset.log" >&2; exit 1; }
done
image=build/cortex-m7/firmware_core/targets/mps2_an500/selftest.elf
echo "== firmware self-test on the emulated Cortex-M7 (qemu-system-arm -M mps2-an500) =="
status=0
toolchain/qemu-run.sh "$image" | tee "$out/selftest-cortex-m7.log" || status=$?
echo "== the same suites on this host =="
build/host/host_sim/slowfeat selftest >"$out/selftest-host.log" || status=$?
tail -n 1 "$out/selftest-host.log"
echo "== memory budget of the firmware image =="
tools/budget.sh --check firmware_core/budgets.txt "$image" build/cortex-m7 | tee "$out/budget.txt" || status=$?
slowfeat=build/host/host_sim/slowfeat
for task in primary secondary; do
  echo "== the twin: one $task-task episode, scripted toward the goal =="
  "$slowfeat" render --task "$task" --policy toward-goal --every 4 --out "$out/twin-$task" || status=$?
done
echo "== Q-network memory (paper configuration) =="
"$slowfeat" net info --config paper | tee "$out/net-info.txt" || status=$?
echo
echo "run.sh: outputs in $out/ (selftest-cortex-m7.log, selftest-host.log, budget.txt,"
echo "        twin-primary/ and twin-secondary/ frames, strips and GIFs, net-info.txt)"
exit "$status"

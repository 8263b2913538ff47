#!/usr/bin/env bash
# The main job: sets up if needed, builds the host program, and runs the quick experiment
# (SPEC section 7: source policy, activation dataset, PCA/SFA/IncSFA, the transfer grid,
# evaluation by the paper's protocol, analysis and the report with every figure; at most
# about 30 minutes on a 2-core machine). Interrupt it at any time and run it again with the
# same OUT_DIR: it resumes.
#
#   tools/run.sh [OUT_DIR] [-- extra slowfeat run options]   default OUT_DIR: runs/<date>-<time>
#   tools/run.sh runs/paper -- --profile paper --seeds 3      (the paper's protocol: hours)
set -euo pipefail
cd "$(dirname "$0")/.."
out="runs/$(date +%Y%m%d-%H%M%S)"
if [ $# -gt 0 ] && [ "$1" != "--" ]; then out="$1"; shift; fi
[ "${1:-}" = "--" ] && shift
tools/setup.sh
mkdir -p "$(dirname "$out")"
log="$(dirname "$out")/build-host.log"
echo "== build (host preset) =="
cmake --preset host >/dev/null
cmake --build --preset host --parallel "$(nproc)" >"$log" 2>&1 ||
  { echo "run.sh: the build failed, see $log" >&2; tail -n 20 "$log" >&2; exit 1; }
echo "== the quick experiment -> $out =="
args=(--profile quick)
[ $# -gt 0 ] && args=("$@")
build/host/host_sim/slowfeat run "${args[@]}" --out "$out"
echo
echo "run.sh: report: $out/report.md (figures in $out/analysis/); every stage's files under $out/"

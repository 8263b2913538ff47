#!/usr/bin/env bash
# Ships an evaluated primary-task training run as a model in models/ (SPEC section 7: a trained
# source policy in the repository, so transfer, the controller and the report can be tried
# without training one). The model directory is laid out like a run directory, so every
# command that takes a source run takes it (--source, collect, run --source, render --policy):
#
#   MODEL/run.json, train_summary.json, episodes.csv     the training run's manifest and log
#   MODEL/configs/{validation,test}.json                  the protocol's configuration sets
#   MODEL/evaluation.json, evaluation/                    the protocol (SPEC 6), learning curve
#   MODEL/checkpoints/episode-NNNNNN.sfb                   the best checkpoint by validation only
#   MODEL/int8/policy.sfb, int8/export.json               `slowfeat export --quantize int8`
#   MODEL/episodes/{blocked,free}/                         one test episode of each kind (render)
#
#   tools/models/ship_source.sh RUN_DIR models/NAME [SLOWFEAT]
set -euo pipefail
run=${1:?usage: ship_source.sh RUN_DIR models/NAME [SLOWFEAT]}
out=${2:?usage: ship_source.sh RUN_DIR models/NAME [SLOWFEAT]}
bin=${3:-build/host/host_sim/slowfeat}
[ -f "$run/evaluation.json" ] || { echo "ship_source.sh: $run has no evaluation.json (slowfeat evaluate $run)" >&2; exit 2; }
[ -e "$out" ] && { echo "ship_source.sh: $out exists; remove it first" >&2; exit 2; }
best=$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["best_checkpoint"])' "$run/evaluation.json")
[ -f "$run/$best" ] || { echo "ship_source.sh: $run/$best (the best checkpoint) is missing" >&2; exit 2; }
tmp="$out.tmp-$$"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/checkpoints" "$tmp/configs" "$tmp/evaluation" "$tmp/episodes"
cp "$run/run.json" "$run/train_summary.json" "$run/episodes.csv" "$run/evaluation.json" "$tmp/"
cp "$run/configs/validation.json" "$run/configs/test.json" "$tmp/configs/"
cp "$run"/evaluation/*.json "$run"/evaluation/results.csv "$run"/evaluation/learning_curve.png "$tmp/evaluation/"
cp "$run/$best" "$tmp/$best"
"$bin" export "$tmp" --quantize int8 --out "$tmp/int8" >/dev/null
rm -f "$tmp/int8/policy_model.cpp" "$tmp/int8/policy_model.h"  # 9 MB of C++: regenerate with slowfeat export
rm -f "$tmp/int8/.lock"  # the export directory's lock, nothing to ship
# One blocked and one free test configuration (the first of each), played by the model.
read -r blocked free < <(/usr/bin/python3 - "$tmp/configs/test.json" <<'PY'
import json, sys
sys.path.insert(0, "build/host/python")
import slowfeat
task, configs = slowfeat.load_configs(sys.argv[1])
env = slowfeat.TwinEnv(task, configs=configs, seed=0)
kinds = {}
for i in range(len(configs)):
    _, info = env.reset(options={"config_index": i})
    kinds.setdefault(bool(info["path_blocked"]), i)
print(kinds[True], kinds[False])
PY
)
for kind in blocked free; do
  index=${!kind}
  "$bin" render --task primary --policy "$tmp" --configs "$tmp/configs/test.json" --index "$index" --seed 1 \
    --every 2 --columns 10 --scale 2 --out "$tmp/episodes/$kind" > "$tmp/episodes/$kind.txt"
  rm -f "$tmp/episodes/$kind"/frame_*.png
done
mv "$tmp" "$out"
trap - EXIT
sed -i "s#$tmp#$out#g" "$out"/episodes/*.txt "$out"/int8/*.json  # the temporary name in what they record
echo "ship_source.sh: $run ($best) -> $out"

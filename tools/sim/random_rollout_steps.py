#!/usr/bin/python3
"""Tip step lengths of random-action rollouts, measured from outside the C++ code.

    tools/sim/random_rollout_steps.py --slowfeat build/host/host_sim/slowfeat --work DIR
        [--configs 60] [--steps 200] [--seed 11] [--reuse-configs]

Per task: samples --configs configurations with `slowfeat render --config-seed 1..N`
(written to DIR/<task>_configs.json, or read from there with --reuse-configs, so that two
builds can be compared on the same configurations), draws uniformly random actions 0..8
from numpy's generator --seed, replays them with `slowfeat rollout` (an episode that
reaches its goal early is padded with -1, as rollout demands) and prints the longest tip
step and how many steps are longer than the action's 2 cm (+1e-6 m). Exit status 1 if any.
"""
import argparse
import json
import re
import shutil
import subprocess
import sys

import numpy as np

STEP_LENGTH = 0.02


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


def sample_configs(exe, task, n, work):
    configs = []
    for seed in range(1, n + 1):
        out = f"{work}/{task}_render{seed}"
        r = run([exe, "render", "--task", task, "--config-seed", str(seed), "--steps", "1",
                 "--policy", "noop", "--out", out])
        if r.returncode != 0:
            sys.exit(f"random_rollout_steps: {exe} render failed: {r.stderr.strip()}")
        with open(f"{out}/config.json") as f:
            configs.append(json.load(f)["configs"][0])
        shutil.rmtree(out)
    return {"format": "slowfeat.sim.configs", "version": 1, "task": task, "configs": configs}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--slowfeat", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--configs", type=int, default=60)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--reuse-configs", action="store_true")
    args = ap.parse_args()
    too_long_total = 0
    for task in ("primary", "secondary"):
        configs_path = f"{args.work}/{task}_configs.json"
        if not args.reuse_configs:
            with open(configs_path, "w") as f:
                json.dump(sample_configs(args.slowfeat, task, args.configs, args.work), f)
        with open(configs_path) as f:
            n = len(json.load(f)["configs"])
        actions = np.random.default_rng(args.seed).integers(0, 9, size=(n, args.steps)).astype(np.int32)
        out = f"{args.work}/{task}_rollout"
        while True:
            np.save(f"{args.work}/{task}_actions.npy", actions)
            r = run([args.slowfeat, "rollout", "--task", task, "--configs", configs_path,
                     "--actions", f"{args.work}/{task}_actions.npy", "--out", out])
            if r.returncode == 0:
                break
            m = re.search(r"entry \[(\d+), (\d+)\] follows the end of the episode", r.stderr)
            if not m:
                sys.exit(f"random_rollout_steps: rollout failed: {r.stderr.strip()}")
            actions[int(m.group(1)), int(m.group(2)):] = -1
        tip, step = np.load(f"{out}/tip.npy"), np.load(f"{out}/step.npy")
        shutil.rmtree(out)
        lengths = np.linalg.norm(tip[1:] - tip[:-1], axis=1)[step[1:] > 0]
        too_long = int((lengths > STEP_LENGTH + 1e-6).sum())
        too_long_total += too_long
        print(f"{task}: {lengths.size} steps, longest {lengths.max():.6g} m "
              f"(2 cm {lengths.max() - STEP_LENGTH:+.2g} m), {too_long} longer than 2 cm + 1e-6 m, "
              f"{int((lengths > 0.021).sum())} longer than 2.1 cm")
    sys.exit(1 if too_long_total else 0)


if __name__ == "__main__":
    main()

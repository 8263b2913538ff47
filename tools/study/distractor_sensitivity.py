#!/usr/bin/env python3
"""How much of a learned policy's choice is decided by the distractors (docs/learning.md).

For test configurations of the primary task, the scripted (toward-goal) path is walked; at
every 5th position along it the scene is rebuilt with the tip there and K other distractor
layouts (positions and colour seeds resampled; tip, goal and obstacle unchanged), and the
network's Q-values are compared across the K frames: the spread of max Q, the action gap,
and how often the greedy action agrees with its most common choice and with the scripted
move. A policy that has learned the task chooses from tip, goal and obstacle alone.

  PYTHONPATH=build/host/python /usr/bin/python3 tools/study/distractor_sensitivity.py MODEL [-k 8] [--configs 40]
"""
import argparse
import copy
import math
import sys

import numpy as np

import slowfeat


def toward(tip, goal):
    d = np.array(goal) - np.array(tip)
    return int(round(math.atan2(d[1], d[0]) / (math.pi / 4))) % 8


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("-k", type=int, default=8, help="distractor layouts per position")
    ap.add_argument("--configs", type=int, default=40)
    ap.add_argument("--seed", type=int, default=5)
    args = ap.parse_args()
    net = slowfeat.QNetwork.load(args.model)
    test = slowfeat.sample_config_sets("primary", 2026, 0, 100, 100)["test"][: args.configs]
    donors = slowfeat.sample_configs("primary", 4000, args.seed)  # distractor layouts to borrow
    rng = np.random.default_rng(args.seed)
    spreads, gaps, agree, scripted, adv_spread = [], [], [], [], []
    for ci, cfg in enumerate(test):
        env = slowfeat.TwinEnv("primary", configs=[cfg], seed=1)
        obs, info = env.reset(seed=1)
        tips = [info["tip"]]
        while True:
            obs, r, term, trunc, info = env.step(toward(info["tip"], info["goal"]))
            tips.append(info["tip"])
            if term or trunc:
                break
        for tip in tips[:-3:5]:
            frames = []
            tries = 0
            while len(frames) < args.k and tries < 50 * args.k:
                tries += 1
                c = copy.deepcopy(cfg)
                c["tip_start"] = list(tip)
                d = donors[int(rng.integers(len(donors)))]
                c["distractors"] = copy.deepcopy(d["distractors"])
                c["distractor_colour_seed"] = int(rng.integers(1 << 31))
                try:
                    e = slowfeat.TwinEnv("primary", configs=[c], seed=int(rng.integers(1 << 31)))
                    o, _ = e.reset()
                except ValueError:
                    continue  # overlaps: try another layout
                frames.append(o)
            if len(frames) < 2:
                continue
            q, _ = net.forward(np.stack(frames))
            q = np.asarray(q)
            a = q.argmax(1)
            mode = np.bincount(a, minlength=9).argmax()
            spreads.append(q.max(1).std())
            adv = q - q.mean(1, keepdims=True)
            adv_spread.append(adv.std(0).mean())
            s = np.sort(q, 1)
            gaps.append(np.median(s[:, -1] - s[:, -2]))
            agree.append(np.mean(a == mode))
            scripted.append(np.mean(a == toward(tip, cfg["goal"])))
    print(f"positions {len(spreads)} x {args.k} distractor layouts ({args.configs} test configurations)")
    print(f"  std of max Q across layouts: median {np.median(spreads):.3f}")
    print(f"  std of each action's advantage (Q - mean Q) across layouts: median {np.median(adv_spread):.3f}")
    print(f"  action gap (best - second): median {np.median(gaps):.3f}")
    print(f"  greedy action = its most common choice at that position: {100*np.mean(agree):.1f} %")
    print(f"  greedy action = the scripted move: {100*np.mean(scripted):.1f} %")


if __name__ == "__main__":
    sys.exit(main())

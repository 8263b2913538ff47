#!/usr/bin/env python3
"""Where and why a learned primary policy fails (docs/learning.md, "Failure analysis").

Plays a checkpoint greedily on the protocol's test configurations (config seed 2026) and
reports, per episode, how it ended and what the camera showed: the goal marker's visible
pixels (the arm is drawn over the goal), the Q-values and the action gap along the episode,
the nearest distractor. Interventions on the same episodes and weights:

  --still-distractors   distractors slowed to 1e-4 m/step where they are
  --corner-distractors  distractors slowed to 1e-4 m/step at three table corners (out of the way)
  --goal-on-top         the goal marker repainted over the arm in every frame the policy
                        sees (tests whether occlusion of the goal by the arm is the cause)

  PYTHONPATH=build/host/python /usr/bin/python3 tools/study/failure_analysis.py \
      RUN/checkpoints/episode-002000.sfb [--still-distractors] [--goal-on-top] [--free-only]
"""
import argparse
import copy
import math
import sys

import numpy as np

import slowfeat

GOAL_RGB = np.array([0, 200, 0])
PIX = 1.0 / 64.0  # metres per pixel (camera square of 1 m)
CENTRES = (np.arange(64) + 0.5) * PIX - 0.5  # pixel centres, column -> x, row -> -y


def goal_pixels(frame):
    o = frame.astype(int)
    return int(((np.abs(o - GOAL_RGB).sum(axis=2)) < 60).sum())


def goal_mask(goal, tip, radius=0.03, tip_radius=0.03):
    """Pixels whose centre lies inside the goal disc and outside the tip disc (tip drawn last)."""
    xs = CENTRES[None, :]
    ys = -CENTRES[:, None]
    in_goal = (xs - goal[0]) ** 2 + (ys - goal[1]) ** 2 < radius ** 2
    in_tip = (xs - tip[0]) ** 2 + (ys - tip[1]) ** 2 < tip_radius ** 2
    return in_goal & ~in_tip


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("--still-distractors", action="store_true")
    ap.add_argument("--corner-distractors", action="store_true")
    ap.add_argument("--goal-on-top", action="store_true")
    ap.add_argument("--free-only", action="store_true")
    ap.add_argument("--epsilon", type=float, default=0.0, help="random actions (default: greedy)")
    ap.add_argument("--seed", type=int, default=1, help="env seed of episode 0 (distractor colours)")
    ap.add_argument("--episodes-out", help="CSV of every step of the failed episodes")
    args = ap.parse_args()

    net = slowfeat.QNetwork.load(args.model)
    test = slowfeat.sample_config_sets("primary", 2026, 0, 100, 100)["test"]
    if args.still_distractors:
        test = copy.deepcopy(test)
        for c in test:
            for d in c["distractors"]:
                v = np.array(d["velocity"], dtype=float)
                d["velocity"] = list(v / np.linalg.norm(v) * 1e-4)
    if args.corner_distractors:
        test = copy.deepcopy(test)
        corners = [(-0.36, -0.46), (0.36, -0.46), (0.36, 0.46), (-0.36, 0.46)]
        for c in test:
            # The three corners farthest from the tip start and the goal, so nothing overlaps.
            far = sorted(corners, key=lambda p: -min(math.dist(p, c["tip_start"]), math.dist(p, c["goal"])))[:3]
            for d, p in zip(c["distractors"], far):
                d["position"] = list(p)
                d["velocity"] = [1e-4, 0.0]
    env = slowfeat.TwinEnv("primary", configs=test, seed=args.seed)
    rows = []
    steps_out = []
    explore = np.random.default_rng(args.seed)
    for i, cfg in enumerate(test):
        obs, info = env.reset(seed=args.seed) if i == 0 else env.reset()
        blocked = bool(info["path_blocked"])
        if args.free_only and blocked:
            # keep the episode index / seed schedule identical: play it out with no-ops
            while True:
                obs, r, term, trunc, info = env.step(8)
                if term or trunc:
                    break
            continue
        d0 = info["d_tip_goal"]
        hidden_steps = 0
        gaps = []
        acts = []
        t = 0
        while True:
            frame = obs
            if args.goal_on_top:
                frame = obs.copy()
                frame[goal_mask(np.array(info["goal"]), np.array(info["tip"]))] = GOAL_RGB
            q, _ = net.forward(frame)
            q = np.asarray(q).reshape(-1)
            a = int(np.argmax(q))
            if explore.uniform() < args.epsilon:
                a = int(explore.integers(9))
            srt = np.sort(q)
            gaps.append(srt[-1] - srt[-2])
            acts.append(a)
            gp = goal_pixels(obs)
            if gp <= 2:
                hidden_steps += 1
            dist = min(math.dist(info["tip"], p) for p in info["distractors"])
            steps_out.append((i, t, info["tip"][0], info["tip"][1], info["d_tip_goal"], gp, a, srt[-1], srt[-1] - srt[-2], dist))
            obs, r, term, trunc, info = env.step(a)
            t += 1
            if term or trunc:
                break
        d1 = info["d_tip_goal"]
        path = 100.0 if term else max(0.0, min(100.0, 100.0 * (d0 - d1) / d0))
        tail = acts[-50:]
        rows.append(dict(i=i, blocked=blocked, success=bool(term), path=path, steps=t, d_end=d1,
                         goal_hidden_steps=hidden_steps, gap_median=float(np.median(gaps)),
                         tail_actions=len(set(tail)), goal=cfg["goal"]))
    for name, sel in (("all", rows), ("blocked", [r for r in rows if r["blocked"]]), ("free", [r for r in rows if not r["blocked"]])):
        if not sel:
            continue
        print(f"{name:8s} n {len(sel):3d}  path {np.mean([r['path'] for r in sel]):5.1f}  success "
              f"{100*np.mean([r['success'] for r in sel]):5.1f}  steps {np.mean([r['steps'] for r in sel]):5.1f}")
    fails = [r for r in rows if not r["success"]]
    print(f"\nfailed episodes: {len(fails)}")
    print(" cfg blk  path  d_end  goal_hidden_steps  median_gap  distinct_actions_last50  goal")
    for r in fails:
        print(f" {r['i']:3d} {int(r['blocked'])}  {r['path']:5.1f}  {r['d_end']:.3f}  {r['goal_hidden_steps']:4d}/{r['steps']}"
              f"  {r['gap_median']:.4f}  {r['tail_actions']}  ({r['goal'][0]:+.2f}, {r['goal'][1]:+.2f})")
    if args.episodes_out:
        with open(args.episodes_out, "w") as f:
            f.write("config,step,tip_x,tip_y,d_tip_goal,goal_px,action,q_max,gap,d_distractor\n")
            for s in steps_out:
                f.write(",".join(f"{v:.5g}" if isinstance(v, float) else str(v) for v in s) + "\n")


if __name__ == "__main__":
    sys.exit(main())

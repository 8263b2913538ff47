#!/usr/bin/python3
"""Checks a `slowfeat rollout` directory from outside the C++ code, with numpy only.

    tools/sim/check_rollout.py DIR --task primary|secondary

Recomputes the reward of every step from the recorded tip, goal and obstacle positions
(paper Eq. 3 with the penalty sign, SPEC section 2), the distances, the terminated /
truncated flags, and the UR10 forward kinematics of the recorded joint angles (standard DH,
base at (-0.60, 0), flange 0.10 m above the base plane, tool pointing down); checks that no
step moves the tip farther than the action's 2 cm and that the tip disc stays on the table.
Exit status 1 with a message naming the array and the frame on the first mismatch.
"""
import argparse
import sys

import numpy as np

D = [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922]
A = [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0]
ALPHA = [np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0]
BASE = np.array([-0.60, 0.0])
FLANGE_HEIGHT = 0.10
TAU = {"primary": 0.21, "secondary": 0.28}
STEP_LENGTH = 0.02
TIP_RADIUS = 0.03
TABLE_HALF = np.array([0.40, 0.50])


def forward(q):
    t = np.eye(4)
    for i in range(6):
        ct, st = np.cos(q[i]), np.sin(q[i])
        ca, sa = np.cos(ALPHA[i]), np.sin(ALPHA[i])
        t = t @ np.array([[ct, -st * ca, st * sa, A[i] * ct],
                          [st, ct * ca, -ct * sa, A[i] * st],
                          [0.0, sa, ca, D[i]],
                          [0.0, 0.0, 0.0, 1.0]])
    return t


def fail(what):
    print(f"check_rollout: {what}", file=sys.stderr)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--task", required=True, choices=sorted(TAU))
    args = ap.parse_args()
    load = lambda name: np.load(f"{args.dir}/{name}.npy")
    frames, episode, step = load("frames"), load("episode"), load("step")
    reward, term, trunc = load("reward"), load("terminated"), load("truncated")
    tip, goal, obst = load("tip"), load("goal"), load("obstacle")
    d_goal, d_obst, joints = load("d_tip_goal"), load("d_tip_obstacle"), load("joints")
    n = len(episode)
    if frames.shape != (n, 64, 64, 3) or frames.dtype != np.uint8:
        fail(f"frames.npy: shape {frames.shape} {frames.dtype}, expected ({n}, 64, 64, 3) uint8")
    if not np.allclose(d_goal, np.linalg.norm(tip - goal, axis=1), rtol=0, atol=1e-12):
        fail("d_tip_goal.npy differs from ||tip - goal||")
    if not np.allclose(d_obst, np.linalg.norm(tip - obst, axis=1), rtol=0, atol=1e-12):
        fail("d_tip_obstacle.npy differs from ||tip - obstacle||")
    tau = TAU[args.task]
    steps = 0
    for i in range(n):
        t = forward(joints[i])
        flange = t[:2, 3] + BASE
        if np.abs(flange - tip[i]).max() > 1e-9 or abs(t[2, 3] - FLANGE_HEIGHT) > 1e-9:
            fail(f"joints.npy[{i}]: FK gives flange {flange}, z {t[2, 3]}, tip is {tip[i]}")
        if abs(t[2, 2] + 1.0) > 1e-9:
            fail(f"joints.npy[{i}]: tool axis z {t[2, 2]}, expected -1 (pointing down)")
        if step[i] == 0:
            if reward[i] != 0 or term[i] or trunc[i]:
                fail(f"frame {i}: a reset frame with reward/flags set")
            continue
        steps += 1
        if episode[i - 1] != episode[i] or step[i - 1] != step[i] - 1:
            fail(f"frame {i}: steps of episode {episode[i]} are not consecutive")
        moved = np.linalg.norm(tip[i] - tip[i - 1])
        if moved > STEP_LENGTH + 1e-6:
            fail(f"tip.npy[{i}]: the tip moved {moved!r} m in one step (at most {STEP_LENGTH} m)")
        if np.any(np.abs(tip[i]) + TIP_RADIUS > TABLE_HALF):
            fail(f"tip.npy[{i}] = {tip[i]}: the tip disc leaves the table")
        if d_goal[i] < 0.05:
            expected = 10.0
        else:
            delta_goal = d_goal[i - 1] - d_goal[i]
            if d_obst[i] > tau:
                expected = 10.0 * delta_goal
            else:
                expected = 10.0 * (delta_goal - max(d_obst[i - 1] - d_obst[i], 0.0))
        if abs(reward[i] - expected) > 1e-9:
            fail(f"reward.npy[{i}] = {reward[i]!r}, Eq. 3 gives {expected!r}")
        if bool(term[i]) != bool(d_goal[i] < 0.05):
            fail(f"terminated.npy[{i}] = {term[i]} with D(tip, goal) = {d_goal[i]}")
        if bool(trunc[i]) != bool(not term[i] and step[i] == 200):
            fail(f"truncated.npy[{i}] = {trunc[i]} at step {step[i]}")
    print(f"check_rollout: {n} frames, {steps} steps of {args.task}: rewards, flags, distances, "
          "joint angles and step lengths agree")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Where the tip heatmaps' extreme cells are, against where the source's own trajectories go.

For a run root with collect/ (the activation dataset) and analysis/heatmap_tip_{sfa,pca}.npy
(`slowfeat analyze`), counts the dataset's decisions per heatmap cell (the tip from each
decision's joint angles by the UR10's forward kinematics, the twin's DH parameters and base
position) and prints, per coverage band, how many cells there are, the mean |z| of the units'
responses (each unit's map standardised over its cells) and how many cells have a unit beyond
|z| > 3.5. A projection whose extremes sit in cells the dataset seldom visits responds to states
outside the data it was fitted on.

    /usr/bin/python3 tools/results/heatmap_coverage.py RUN_ROOT
"""
import json
import os
import sys

import numpy as np

# host_sim/include/slowfeat/sim/ur10_kinematics.h and sim/task.h
DH_D = [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922]
DH_A = [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0]
DH_ALPHA = [np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0]
BASE = np.array([-0.60, 0.0])
HALF_X, HALF_Y = 0.40, 0.50
BANDS = ((0, 0), (1, 3), (4, 9), (10, 29), (30, None))


def fail(msg):
    sys.exit("heatmap_coverage.py: " + msg)


def flange_xy(q):
    t = np.eye(4)
    for i in range(6):
        ct, st, ca, sa = np.cos(q[i]), np.sin(q[i]), np.cos(DH_ALPHA[i]), np.sin(DH_ALPHA[i])
        t = t @ np.array([[ct, -st * ca, st * sa, DH_A[i] * ct], [st, ct * ca, -ct * sa, DH_A[i] * st],
                          [0.0, sa, ca, DH_D[i]], [0.0, 0.0, 0.0, 1.0]])
    return t[:2, 3]


def main():
    if len(sys.argv) != 2:
        fail("usage: heatmap_coverage.py RUN_ROOT")
    root = sys.argv[1]
    for rel in ("collect/joints.npy", "collect/goal.npy", "collect/d_tip_goal.npy", "analysis/analysis.json"):
        if not os.path.exists(os.path.join(root, rel)):
            fail(f"{os.path.join(root, rel)} is missing (run slowfeat collect and slowfeat analyze first)")
    joints = np.load(os.path.join(root, "collect/joints.npy"))
    tips = np.array([flange_xy(q) for q in joints]) + BASE
    # The kinematics must be the twin's: the dataset's own tip-goal distances check it.
    goal, d = np.load(os.path.join(root, "collect/goal.npy")), np.load(os.path.join(root, "collect/d_tip_goal.npy"))
    err = np.abs(np.linalg.norm(tips - goal[:, :2], axis=1) - d.ravel()).max()
    if err > 1e-6:
        fail(f"the forward kinematics disagree with collect/d_tip_goal.npy by {err:.3g} m")
    grid = json.load(open(os.path.join(root, "analysis/analysis.json")))["heatmaps"]["grid"]
    col = np.clip(((tips[:, 0] + HALF_X) / (2 * HALF_X) * grid).astype(int), 0, grid - 1)
    row = np.clip(((HALF_Y - tips[:, 1]) / (2 * HALF_Y) * grid).astype(int), 0, grid - 1)  # row 0 = +y
    visits = np.zeros((grid, grid), int)
    np.add.at(visits, (row, col), 1)
    print(f"{root}: {len(tips)} decisions on a {grid} x {grid} grid; median {np.median(visits):.0f} per cell, "
          f"{(visits == 0).sum()} cells never visited")
    for name in ("sfa", "pca"):
        path = os.path.join(root, f"analysis/heatmap_tip_{name}.npy")
        if not os.path.exists(path):
            continue
        m = np.load(path)
        with np.errstate(invalid="ignore"):
            z = np.abs((m - np.nanmean(m, axis=(1, 2), keepdims=True)) / np.nanstd(m, axis=(1, 2), keepdims=True))
        drawn = ~np.all(np.isnan(z), axis=0)
        mean_z = np.where(drawn, np.nanmean(np.where(drawn, z, 0.0), axis=0), np.nan)
        max_z = np.where(drawn, np.nanmax(np.where(drawn, z, 0.0), axis=0), np.nan)
        print(f"{name.upper()} ({m.shape[0]} units)\n  dataset decisions | cells | mean |z| | mean of the largest |z| | cells with a unit above 3.5")
        for lo, hi in BANDS:
            sel = drawn & (visits >= lo) & (visits <= (hi if hi is not None else visits.max()))
            label = f"{lo}+" if hi is None else (f"{lo}" if lo == hi else f"{lo}-{hi}")
            print(f"  {label:>17} | {sel.sum():5d} | {mean_z[sel].mean():8.2f} | {max_z[sel].mean():23.2f} | {(max_z[sel] > 3.5).sum():5d}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Where the tip heatmaps' extreme cells are, against where the source's own trajectories go.

For a run root analysed by `slowfeat analyze` (analysis/heatmap_tip_{sfa,pca}.npy and
analysis/heatmap_tip_visits.npy: the activation dataset's decisions per cell, the tip from each
decision's joint angles, checked there against the dataset's tip-goal distances), prints, per
coverage band, how many cells there are, the mean |z| of the units' responses (each unit's map
standardised over its cells) and how many cells have a unit beyond |z| > 3.5. A projection whose
extremes sit in cells the dataset seldom visits responds to states outside the data it was
fitted on.

    /usr/bin/python3 tools/results/heatmap_coverage.py RUN_ROOT
"""
import os
import sys

import numpy as np

BANDS = ((0, 0), (1, 3), (4, 9), (10, 29), (30, None))


def fail(msg):
    sys.exit("heatmap_coverage.py: " + msg)


def main():
    if len(sys.argv) != 2:
        fail("usage: heatmap_coverage.py RUN_ROOT")
    root = sys.argv[1]
    path = os.path.join(root, "analysis", "heatmap_tip_visits.npy")
    if not os.path.exists(path):
        fail(f"{path} is missing (run slowfeat collect and slowfeat analyze first)")
    visits = np.load(path)
    grid = visits.shape[0]
    print(f"{root}: {visits.sum()} decisions on a {grid} x {grid} grid; median {np.median(visits):.0f} per cell, "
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

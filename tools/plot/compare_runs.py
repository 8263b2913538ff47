#!/usr/bin/env python3
"""Learning curves of several training runs side by side, grouped by label (e.g. fp32 and
bf16 seeds): left, the fraction of training episodes that reached the goal (moving average
over --window episodes, from RUN_DIR/episodes.csv); right, the test % path covered at every
checkpoint (mean over the protocol's test results, from RUN_DIR/evaluation.json), with the
random and scripted reference policies. Runs of one label share a colour.

    /usr/bin/python3 tools/plot/compare_runs.py --run fp32=RUN_A --run bf16=RUN_B ... --out PNG
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from atomic_png import save_png_atomic  # noqa: E402


def read_run(path):
    episodes, reached = [], []
    csv_path = os.path.join(path, "episodes.csv")
    try:
        with open(csv_path, newline="") as f:
            for row in csv.DictReader(f):
                episodes.append(int(row["episode"]))
                reached.append(float(row["reached"]))
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"compare_runs.py: cannot read {csv_path}: {e}")
    ev_path = os.path.join(path, "evaluation.json")
    try:
        with open(ev_path) as f:
            ev = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"compare_runs.py: cannot read {ev_path} (run `slowfeat evaluate {path}` first): {e}")
    return episodes, reached, ev


def moving_average(v, w):
    out, total = [], 0.0
    for i, x in enumerate(v):
        total += x
        if i >= w:
            total -= v[i - w]
        out.append(100.0 * total / min(i + 1, w))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", action="append", required=True, metavar="LABEL=RUN_DIR")
    ap.add_argument("--window", type=int, default=50)
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    if a.window < 1:
        sys.exit(f"compare_runs.py: --window {a.window}: expected 1 or more")
    runs = []
    for spec in a.run:
        label, sep, path = spec.partition("=")
        if not sep or not label or not path:
            sys.exit(f"compare_runs.py: --run {spec!r}: expected LABEL=RUN_DIR")
        runs.append((label, path) + read_run(path))
    labels = list(dict.fromkeys(r[0] for r in runs))
    colours = {lab: f"C{i}" for i, lab in enumerate(labels)}
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.0))
    shown = set()
    for label, path, episodes, reached, ev in runs:
        first = label not in shown
        shown.add(label)
        left.plot(episodes, moving_average(reached, a.window), color=colours[label], lw=1.0, alpha=0.8,
                  label=label if first else None)
        cps = ev["checkpoints"]
        right.plot([c["episode"] for c in cps], [c["test"]["all"]["path_pct"]["mean"] for c in cps], "-o",
                   color=colours[label], alpha=0.8, label=label if first else None)
    ref = runs[0][4].get("reference", {})
    for name, style in (("random", ":"), ("scripted", "--")):
        if name in ref:
            right.axhline(ref[name]["test"]["all"]["path_pct"]["mean"], color="grey", ls=style, lw=1.0,
                          label=f"{name} policy")
    left.set_xlabel("training episode")
    left.set_ylabel(f"episodes reaching the goal, % (last {a.window})")
    right.set_xlabel("checkpoint (training episodes)")
    right.set_ylabel("test % path covered")
    for ax in (left, right):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if a.title:
        fig.suptitle(a.title)
    fig.tight_layout()
    try:
        save_png_atomic(fig, a.out, 120)
    except OSError as e:
        sys.exit(f"compare_runs.py: cannot write {a.out}: {e}")


if __name__ == "__main__":
    main()

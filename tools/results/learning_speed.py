#!/usr/bin/python3
"""How fast each transfer mode learns its training configurations, beside how well it generalises.

The paper's protocol tests a target run every 500 episodes; on this twin most runs are at their
best by the first checkpoint, so the protocol's curves cannot show which mode learns faster. The
training log can: every target run's episodes.csv records whether each episode reached the goal.
For every finished run of a run root (targets/*/episodes.csv with evaluation.json beside it) this
prints the first episode at which the success rate over the last WINDOW training episodes
reaches 50 % and 80 % (exploration included: every mode decays epsilon on the same schedule),
the training success over the run's last 500 episodes, and the run's protocol test result (% path
at the best checkpoint, unseen configurations); then the same per (N, mode), as the mean over
the seeds that reached the level (with how many did).

    /usr/bin/python3 tools/results/learning_speed.py RUN_ROOT [--window 50]
"""
import argparse
import csv
import json
import os
import sys

LEVELS = (0.5, 0.8)
MODE_ORDER = ("none", "full", "pca", "sfa", "incsfa", "controller")


def fail(msg):
    sys.exit("learning_speed.py: " + msg)


def first_episode_at(reached, window, level):
    """The first episode (1-based) whose last `window` episodes reached the goal at rate >= level."""
    total = 0
    for i, r in enumerate(reached):
        total += r
        if i >= window:
            total -= reached[i - window]
        if i + 1 >= window and total >= level * window:
            return i + 1
    return None


def read_run(run_dir, window):
    try:
        return parse_run(run_dir, window)
    except (KeyError, TypeError, ValueError) as e:  # json.JSONDecodeError is a ValueError
        fail(f"{run_dir}: not a finished target run's files ({type(e).__name__}: {e})")


def parse_run(run_dir, window):
    with open(os.path.join(run_dir, "episodes.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "reached" not in rows[0]:
        fail(f"{run_dir}/episodes.csv has no 'reached' column")
    reached = [int(float(r["reached"])) for r in rows]
    with open(os.path.join(run_dir, "run.json")) as f:
        run = json.load(f)
    with open(os.path.join(run_dir, "evaluation.json")) as f:
        evaluation = json.load(f)
    cfg = run["config"]
    tail = reached[-500:]
    return {
        "name": os.path.basename(run_dir),
        "mode": cfg["transfer"]["mode"],
        "N": cfg["configs"],
        "seed": cfg["seed"],
        "episodes": len(reached),
        "to_level": [first_episode_at(reached, window, lv) for lv in LEVELS],
        "train_success_tail": 100.0 * sum(tail) / len(tail),
        "test_path": evaluation["test"]["all"]["path_pct"]["mean"],
    }


def runs_of(root, window):
    targets = os.path.join(root, "targets")
    if not os.path.isdir(targets):
        fail(f"{targets} is missing (not a run root of slowfeat run?)")
    out = []
    for name in sorted(os.listdir(targets)):
        d = os.path.join(targets, name)
        if all(os.path.exists(os.path.join(d, f)) for f in ("episodes.csv", "run.json", "evaluation.json")):
            out.append(read_run(d, window))
    if not out:
        fail(f"{targets} holds no evaluated run (episodes.csv, run.json and evaluation.json)")
    return out


def level_text(values):
    hit = [v for v in values if v is not None]
    if not hit:
        return f"not reached (0 of {len(values)})"
    mean = sum(hit) / len(hit)
    return f"{mean:.0f}" + ("" if len(hit) == len(values) else f" ({len(hit)} of {len(values)} seeds)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root")
    ap.add_argument("--window", type=int, default=50, help="training episodes per success rate (default 50)")
    a = ap.parse_args()
    if a.window < 1:
        fail(f"--window {a.window}: must be at least 1")
    runs = runs_of(a.root, a.window)
    heads = " | ".join(f"to {int(lv * 100)} %" for lv in LEVELS)
    print(f"{a.root}: {len(runs)} evaluated target runs; training success over {a.window} episodes\n")
    print(f"| run | {heads} | training success, last 500 | test % path |")
    print("| --- |" + " ---: |" * (len(LEVELS) + 2))
    for r in runs:
        lv = " | ".join("-" if e is None else str(e) for e in r["to_level"])
        print(f"| {r['name']} | {lv} | {r['train_success_tail']:.1f} | {r['test_path']:.1f} |")
    print(f"\n| N | mode | seeds | {heads} | training success, last 500 | test % path |")
    print("| ---: | --- | ---: |" + " ---: |" * (len(LEVELS) + 2))
    order = {m: i for i, m in enumerate(MODE_ORDER)}
    cells = sorted({(r["N"], r["mode"]) for r in runs}, key=lambda c: (c[0], order.get(c[1], len(order)), c[1]))
    for n, mode in cells:
        rs = [r for r in runs if (r["N"], r["mode"]) == (n, mode)]
        lv = " | ".join(level_text([r["to_level"][i] for r in rs]) for i in range(len(LEVELS)))
        tail = sum(r["train_success_tail"] for r in rs) / len(rs)
        test = sum(r["test_path"] for r in rs) / len(rs)
        print(f"| {n} | {mode} | {len(rs)} | {lv} | {tail:.1f} | {test:.1f} |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The learnability study's table (docs/learning.md) from evaluated training runs.

Each argument is LABEL=RUN_DIR[,RUN_DIR...] (the seeds of one setting). For every setting it
prints the protocol's result (test results at the best checkpoint by validation; checkpoints at
multiples of --every episodes only, as SPEC section 6 evaluates every 500), as the mean over
seeds with the spread between seeds, split by blocked / free at the start, and the stuck rate
(the loop symptom).

    /usr/bin/python3 tools/study/learning_table.py [--every 500] base=runs/base_s1,runs/base_s2 ...
"""
import argparse
import json
import os
import statistics
import sys


def best_result(run_dir, every):
    ev = json.load(open(os.path.join(run_dir, "evaluation.json")))
    cps = [c for c in ev["checkpoints"] if c["episode"] % every == 0]
    if not cps:
        sys.exit(f"{run_dir}: no checkpoint at a multiple of {every} episodes")
    best = max(cps, key=lambda c: c["validation"]["all"]["path_pct"]["mean"])
    t = best["test"]
    pick = lambda m, g: t[g][m]["mean"]
    return {"episode": best["episode"],
            **{f"{m}_{g}": pick(m, g) for m in ("path_pct", "success_pct", "stuck_pct") for g in ("all", "blocked", "free")}}


def cell(values):
    m = statistics.mean(values)
    return f"{m:.1f}" if len(values) == 1 else f"{m:.1f} ± {statistics.stdev(values):.1f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--every", type=int, default=500)
    ap.add_argument("settings", nargs="+")
    a = ap.parse_args()
    print("| setting | seeds | best episode | % path all / blocked / free | success % all / blocked / free | stuck % |")
    print("| --- | --- | --- | --- | --- | --- |")
    first = None
    for s in a.settings:
        label, dirs = s.split("=", 1)
        first = first or dirs.split(",")[0]
        rs = [best_result(d, a.every) for d in dirs.split(",")]
        col = lambda k: [r[k] for r in rs]
        print(f"| {label} | {len(rs)} | {', '.join(str(r['episode']) for r in rs)} | "
              f"{cell(col('path_pct_all'))} / {cell(col('path_pct_blocked'))} / {cell(col('path_pct_free'))} | "
              f"{cell(col('success_pct_all'))} / {cell(col('success_pct_blocked'))} / {cell(col('success_pct_free'))} | "
              f"{cell(col('stuck_pct_all'))} |")
    # The reference policies on the same test sets and seeds (the first run's evaluation).
    ref = json.load(open(os.path.join(first, "evaluation.json")))["reference"]
    for name in ("random", "scripted"):
        t = ref[name]["test"]
        v = lambda m: " / ".join(f"{t[g][m]['mean']:.1f}" for g in ("all", "blocked", "free"))
        print(f"| *{name} policy* | - | - | {v('path_pct')} | {v('success_pct')} | {t['all']['stuck_pct']['mean']:.1f} |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Learning curve of one training run: test % path covered vs episode (mean and standard
deviation over the protocol's test results at every checkpoint), the validation mean, the
best checkpoint by validation, and the random and scripted reference policies as horizontal
lines. Reads RUN_DIR/evaluation.json (slowfeat evaluate), writes
RUN_DIR/evaluation/learning_curve.png (atomically).

    /usr/bin/python3 tools/plot/learning_curve.py RUN_DIR [--out PNG]
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save_atomic(fig, path):
    tmp = f"{path}.tmp-{os.getpid()}.png"
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--out")
    a = ap.parse_args()
    path = os.path.join(a.run_dir, "evaluation.json")
    try:
        with open(path) as f:
            ev = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"learning_curve.py: cannot read {path}: {e}")
    cps = ev["checkpoints"]
    x = [c["episode"] for c in cps]
    fig, ax = plt.subplots(figsize=(8.0, 4.0))
    for group, style in (("all", "-o"), ("blocked", ":^"), ("free", ":v")):
        m = [c["test"][group]["path_pct"]["mean"] for c in cps]
        s = [c["test"][group]["path_pct"]["std"] for c in cps]
        label = "test" if group == "all" else f"test, {group} at start"
        ax.errorbar(x, m, yerr=s if group == "all" else None, fmt=style, capsize=3, label=label,
                    alpha=1.0 if group == "all" else 0.6)
    ax.plot(x, [c["validation"]["all"]["path_pct"]["mean"] for c in cps], "--", color="grey", label="validation")
    best = ev["best_episode"]
    ax.axvline(best, color="grey", lw=0.8)
    ax.annotate("best (validation)", (best, 2), rotation=90, fontsize=7, color="grey", ha="right")
    for name, colour in (("random", "tab:red"), ("scripted", "tab:green")):
        ref = ev["reference"][name]["test"]["all"]["path_pct"]["mean"]
        ax.axhline(ref, color=colour, lw=1.2, ls="-.", label=f"{name} policy ({ref:.1f})")
    ax.set_xlabel("training episode")
    ax.set_ylabel("% of the path covered (test)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{ev['task']} task: {os.path.basename(os.path.abspath(a.run_dir))}", fontsize=10)
    ax.grid(alpha=0.3)
    # Outside the axes: inside, it hides the curves or the best-checkpoint mark.
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    out = a.out or os.path.join(a.run_dir, "evaluation", "learning_curve.png")
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    fig.tight_layout()
    save_atomic(fig, out)


if __name__ == "__main__":
    main()

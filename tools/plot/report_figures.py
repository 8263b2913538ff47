#!/usr/bin/env python3
"""Figures of a run root's report, from RUN_ROOT/analysis/statistics.json and analysis.json
(slowfeat analyze + slowfeat report), written atomically into RUN_ROOT/analysis/:

  fig_transfer_vs_configs.png   test % path covered vs N per mode, error bars (the paper's main figure)
  fig_curves.png                test % path covered vs training episode, one panel per N
  fig_correlations.png          sorted |r| of every unit with each high-level feature
  fig_heatmap_{tip,rel_goal,rel_obstacle}.png   first 20 SFA and PCA units' mean responses
  fig_neurons.png               the full-layer neurons most correlated with D(tip, goal) / D(tip, obstacle)

    /usr/bin/python3 tools/plot/report_figures.py RUN_ROOT
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
from atomic_png import save_png_atomic  # noqa: E402

# One colour per transfer mode (a mode missing here fell back on matplotlib's cycle and drew
# controller in full's blue).
COLOURS = {"none": "tab:grey", "full": "tab:blue", "pca": "tab:green", "sfa": "tab:red", "incsfa": "tab:purple",
           "controller": "tab:orange"}


def save(fig, path):
    save_png_atomic(fig, path, dpi=110)


def reference_lines(ax, stats):
    ref = stats.get("reference") or {}
    for name, colour in (("random", "black"), ("scripted", "tab:olive")):
        if name in ref:
            v = float(np.mean(ref[name]["test_path"]))
            ax.axhline(v, color=colour, ls="-.", lw=1, label=f"{name} policy ({v:.1f})")


def transfer_vs_configs(stats, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    configs = stats["configs"]
    for m in stats["modes"]:
        xs, ys, es = [], [], []
        for n in configs:
            c = stats["transfer"][str(n)]["modes"].get(m)
            if c:
                xs.append(n), ys.append(c["path_mean"]), es.append(c["path_std"])
        if xs:
            ax.errorbar(xs, ys, yerr=es, fmt="-o", capsize=3, color=COLOURS.get(m), label=f"transfer:{m}")
    reference_lines(ax, stats)
    ax.set_xscale("log")
    ax.set_xticks(configs)
    ax.set_xticklabels([str(n) for n in configs])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # only the N of the grid
    ax.set_xlabel("training configurations N (secondary task)")
    ax.set_ylabel("test % of the path covered")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    save(fig, out)


def curves(stats, out):
    configs = stats["configs"]
    fig, axes = plt.subplots(1, len(configs), figsize=(4.2 * len(configs), 3.6), squeeze=False)
    for ax, n in zip(axes[0], configs):
        for m in stats["modes"]:
            c = stats["transfer"][str(n)]["modes"].get(m)
            if not c:
                continue
            x = [p["episode"] for p in c["curve"]]
            y = [p["mean"] for p in c["curve"]]
            e = [p["seed_std"] for p in c["curve"]]
            ax.errorbar(x, y, yerr=e if c["seeds"] > 1 else None, fmt="-o", ms=3, capsize=2, color=COLOURS.get(m),
                        label=m)
        reference_lines(ax, stats)
        ax.set_title(f"N = {n}", fontsize=9)
        ax.set_xlabel("episode")
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("test % path covered")
    axes[0][-1].legend(fontsize=6)
    save(fig, out)


def correlations(analysis, out):
    corr = analysis.get("correlations")
    if not corr:
        return False
    order = ["D(tip, goal)", "D(tip, obstacle)", "path blocked", "joint 1", "joint 2", "joint 3", "joint 4",
             "joint 5", "joint 6"]
    fig, axes = plt.subplots(3, 3, figsize=(11, 8.5))
    styles = {"full": ("tab:blue", "-"), "pca": ("tab:green", "-"), "sfa": ("tab:red", "-"),
              "incsfa": ("tab:purple", "--")}
    for ax, feat in zip(axes.flat, order):
        for space, (colour, ls) in styles.items():
            if space not in corr:
                continue
            e = next(x for x in corr[space]["table"] if x["feature"] == feat)
            if "undefined" in e:
                ax.text(0.5, 0.5, f"{feat}: constant in the twin\n(r undefined)", ha="center", va="center",
                        transform=ax.transAxes, fontsize=8)
                break
            ax.plot(range(1, len(e["abs_sorted"]) + 1), e["abs_sorted"], ls, color=colour, label=space)
        ax.set_title(feat, fontsize=9)
        ax.set_xscale("log")
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("units, sorted by |r|")
    for ax in axes[:, 0]:
        ax.set_ylabel("|r|")
    save(fig, out)
    return True


def heatmap_grid(root, analysis, which, out):
    h = analysis.get("heatmaps")
    if not h or which not in h["files"]:
        return False
    spaces = [s for s in ("sfa", "pca") if s in h["files"][which]]
    ext = h["extent"][which]
    # The tip map's cells the source's dataset never visits: a response there is to states
    # outside the data the projection was fitted on (docs/experiment.md). Never, not "seldom":
    # 100 episodes leave most cells with fewer than 10 decisions, and dots on all of them hide
    # the maps.
    rare = None
    if "visits" in h["files"][which]:
        visits = np.load(os.path.join(root, "analysis", h["files"][which]["visits"]))
        g = visits.shape[0]
        rows, cols = np.nonzero(visits == 0)
        rare = (ext[0] + (cols + 0.5) * (ext[1] - ext[0]) / g, ext[3] - (rows + 0.5) * (ext[3] - ext[2]) / g)
    fig, axes = plt.subplots(4 * len(spaces), 5, figsize=(9, 7.6 * len(spaces)))
    for si, space in enumerate(spaces):
        maps = np.load(os.path.join(root, "analysis", h["files"][which][space]))
        for u in range(min(20, maps.shape[0])):
            ax = axes[4 * si + u // 5][u % 5]
            ax.imshow(maps[u], extent=(ext[0], ext[1], ext[2], ext[3]), cmap="viridis", aspect="auto")
            ax.set_title(f"{space.upper()} {u + 1}", fontsize=7)
            ax.set_xticks([]), ax.set_yticks([])
            if rare is not None:
                ax.plot(rare[0], rare[1], ".", color="white", ms=1.5)
            if which != "tip":
                ax.plot([0], [0], "w+", ms=5)
    names = {"tip": "tip position", "rel_goal": "goal - tip", "rel_obstacle": "obstacle - tip"}
    title = f"mean response vs {names[which]}"
    if rare is not None:
        title += "\nwhite dots: cells the source's dataset never visits"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.975 if len(spaces) > 1 else 0.95), h_pad=0.6, w_pad=0.4)
    save(fig, out)
    return True


def neurons(root, analysis, out):
    h = analysis.get("heatmaps")
    if not h:
        return False
    fig, axes = plt.subplots(1, 2, figsize=(7, 3.4))
    for ax, which, idx, feat in ((axes[0], "rel_goal", 0, "D(tip, goal)"), (axes[1], "rel_obstacle", 1, "D(tip, obstacle)")):
        maps = np.load(os.path.join(root, "analysis", h["files"][which]["neurons"]))
        ext = h["extent"][which]
        im = ax.imshow(maps[idx], extent=(ext[0], ext[1], ext[2], ext[3]), cmap="viridis", aspect="auto")
        ax.plot([0], [0], "w+", ms=6)
        ax.set_title(f"neuron {h['neurons'][feat]} (max |r| with {feat})\nvs {which.replace('_', ' ')}", fontsize=8)
        fig.colorbar(im, ax=ax, fraction=0.046)
    save(fig, out)
    return True


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = sys.argv[1]
    a = os.path.join(root, "analysis")
    try:
        stats = json.load(open(os.path.join(a, "statistics.json")))
        analysis = json.load(open(os.path.join(a, "analysis.json")))
    except (OSError, ValueError) as e:
        sys.exit(f"report_figures.py: {e}")
    transfer_vs_configs(stats, os.path.join(a, "fig_transfer_vs_configs.png"))
    curves(stats, os.path.join(a, "fig_curves.png"))
    correlations(analysis, os.path.join(a, "fig_correlations.png"))
    for which in ("tip", "rel_goal", "rel_obstacle"):
        heatmap_grid(root, analysis, which, os.path.join(a, f"fig_heatmap_{which}.png"))
    neurons(root, analysis, os.path.join(a, "fig_neurons.png"))


if __name__ == "__main__":
    main()

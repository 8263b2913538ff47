#!/usr/bin/python3
"""Do the transferred features keep their spread on the new task? The projections of a run root
(features/{pca,sfa,incsfa}: mean.npy, matrix.npy) were fitted on the source's hidden layer on
the primary task (collect/hidden.npy); a target run feeds them the hidden layer on the secondary
task. Given a second activation dataset recorded there, this prints per projection: the
features' RMS on either dataset (the scale the new network's last layer sees, beside the hidden
layer's own), the ratio of each component's standard deviation on the new task to the fitted
one (median, max, how many components exceed 3x), the shift of each component's mean in fitted
standard deviations, and the tails (median kurtosis, 3 for a Gaussian; the share of values beyond 5
standard deviations).

    slowfeat collect models/source-primary --out ACT2 --episodes 100 --task secondary
    /usr/bin/python3 tools/results/feature_shift.py RUN_ROOT ACT2
"""
import os
import sys

import numpy as np
from projection_files import METHODS, fitted_projections, load_array

TOOL = "feature_shift.py"


def fail(msg):
    sys.exit(TOOL + ": " + msg)


def load(path):
    return load_array(path, TOOL)


def tails(f, sd):
    """Median kurtosis and the share of |z| > 5 of the components with a spread (z by `sd`)."""
    z = f / sd
    zc = z - z.mean(0)
    kurt = (zc ** 4).mean(0) / np.maximum(zc.var(0), 1e-300) ** 2
    return float(np.median(kurt)), 100.0 * float((np.abs(zc) > 5).mean())


def main():
    if len(sys.argv) != 3:
        fail("usage: feature_shift.py RUN_ROOT SECOND_COLLECT_DIR")
    root, other = sys.argv[1:]
    fitted = load(os.path.join(root, "collect", "hidden.npy"))
    new = load(os.path.join(other, "hidden.npy"))
    if fitted.ndim != 2 or new.ndim != 2 or fitted.shape[1] != new.shape[1]:
        fail(f"the two hidden.npy have shapes {fitted.shape} and {new.shape}: not the same layer")
    fits = fitted_projections(root)
    if not fits:
        fail(f"{root}/features holds none of {', '.join(METHODS)} (matrix.npy)")
    rms = lambda a: float(np.sqrt((a ** 2).mean()))  # noqa: E731
    print(f"hidden layer ({fitted.shape[1]} units): RMS {rms(fitted):.3f} on the fitted data "
          f"({fitted.shape[0]} rows), {rms(new):.3f} on {other} ({new.shape[0]} rows)")
    print("| projection | RMS fitted / new | sd ratio median / max (> 3x) | mean shift median / max (sd) |"
          " kurtosis fitted / new | |z| > 5 fitted / new (%) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for m, d in fits:
        w, mu = load(os.path.join(d, "matrix.npy")), load(os.path.join(d, "mean.npy"))
        if w.ndim != 2 or w.shape[1] != fitted.shape[1] or mu.shape != (fitted.shape[1],):
            fail(f"{d}: matrix {w.shape} / mean {mu.shape} do not fit a {fitted.shape[1]}-unit layer")
        f_fit, f_new = (fitted - mu) @ w.T, (new - mu) @ w.T
        sd = f_fit.std(0, ddof=1)
        live = sd > 1e-9 * max(float(sd.max()), 1e-300)  # components with a spread (IncSFA may hold dead ones)
        ratio = f_new[:, live].std(0, ddof=1) / sd[live]
        shift = np.abs(f_new[:, live].mean(0) - f_fit[:, live].mean(0)) / sd[live]
        k_fit, t_fit = tails(f_fit[:, live], sd[live])
        k_new, t_new = tails(f_new[:, live], sd[live])
        dead = "" if live.all() else f" ({int((~live).sum())} of {live.size} components without spread left out)"
        print(f"| {m}{dead} | {rms(f_fit):.3f} / {rms(f_new):.3f} | {np.median(ratio):.2f} / {ratio.max():.2f} "
              f"({int((ratio > 3).sum())}) | {np.median(shift):.2f} / {shift.max():.2f} | {k_fit:.1f} / {k_new:.1f} |"
              f" {t_fit:.2f} / {t_new:.2f} |")


if __name__ == "__main__":
    main()

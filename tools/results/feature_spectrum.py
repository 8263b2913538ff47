#!/usr/bin/python3
"""Where in the source layer's spectrum each projection's features draw their variance from.

A feature f = w . (h - mean) of the hidden layer h has variance sum_j (w . v_j)^2 lambda_j over
the eigenpairs (lambda_j, v_j) of the hidden layer's covariance. PCA keeps the directions of
largest variance; SFA whitens every direction above its rank threshold (1e-10 of the largest
eigenvalue), so a slow direction of tiny variance in the source's layer becomes a unit-variance
feature. For every projection of a run root (features/{pca,sfa,incsfa}) and the dataset it was
fitted on (collect/hidden.npy), this prints how many eigenvalues lie above FLOOR x the largest,
the median and mean share of a feature's variance that comes from the directions below it, and how many
features draw more than half their variance from there (the first 20 features' shares beside).

    /usr/bin/python3 tools/results/feature_spectrum.py RUN_ROOT [--floor 2e-3]
"""
import argparse
import os
import sys

import numpy as np
from projection_files import METHODS, fitted_projections, load_array

TOOL = "feature_spectrum.py"


def fail(msg):
    sys.exit(TOOL + ": " + msg)


def load(path):
    return load_array(path, TOOL)


def shares_below(w, lam, vecs, floor):
    """Per feature (row of w): the share of its variance from eigen-directions with
    lambda <= floor x max lambda; NaN for a feature without variance."""
    contrib = (w @ vecs) ** 2 * lam  # k x D
    total = contrib.sum(1)
    below = contrib[:, lam <= floor * lam.max()].sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, below / total, np.nan)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root")
    ap.add_argument("--floor", type=float, default=2e-3,
                    help="eigenvalue floor as a fraction of the largest (default 2e-3, IncSFA's rank threshold)")
    a = ap.parse_args()
    if not 0.0 < a.floor < 1.0:
        fail(f"--floor {a.floor}: must lie in (0, 1)")
    hidden = load(os.path.join(a.root, "collect", "hidden.npy"))
    if hidden.ndim != 2 or hidden.shape[0] < 2:
        fail(f"{a.root}/collect/hidden.npy has shape {hidden.shape}: not a samples x units matrix")
    fits = fitted_projections(a.root)
    if not fits:
        fail(f"{a.root}/features holds none of {', '.join(METHODS)} (matrix.npy)")
    lam, vecs = np.linalg.eigh(np.cov(hidden, rowvar=False))
    lam = np.clip(lam, 0.0, None)
    above = int((lam > a.floor * lam.max()).sum())
    live = int((lam > 1e-10 * lam.max()).sum())
    print(f"{a.root}: hidden layer {hidden.shape[0]} x {hidden.shape[1]}; {live} eigenvalues above 1e-10 x the "
          f"largest, {above} above {a.floor:g} x the largest")
    print(f"| projection | features with variance | share below {a.floor:g}: median / mean | features > 50 % below |"
          " first 20 features' shares |")
    print("| --- | ---: | ---: | ---: | --- |")
    for m, d in fits:
        w = load(os.path.join(d, "matrix.npy"))
        if w.ndim != 2 or w.shape[1] != hidden.shape[1]:
            fail(f"{d}/matrix.npy has shape {w.shape}: not k x {hidden.shape[1]}")
        s = shares_below(w, lam, vecs, a.floor)
        ok = ~np.isnan(s)
        first = " ".join(f"{v:.2f}" if not np.isnan(v) else "-" for v in s[:20])
        median = float(np.median(s[ok])) if ok.any() else float("nan")
        mean = float(np.mean(s[ok])) if ok.any() else float("nan")
        print(f"| {m} | {int(ok.sum())} of {len(s)} | {median:.2f} / {mean:.2f} | {int((s[ok] > 0.5).sum())} | {first} |")


if __name__ == "__main__":
    main()

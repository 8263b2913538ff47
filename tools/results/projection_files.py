"""The arrays of a run root that the feature studies (feature_shift.py, feature_spectrum.py)
read: the fitted projections under features/ and the activation datasets, as float64."""
import os
import sys

import numpy as np

METHODS = ("pca", "sfa", "incsfa")


def load_array(path, tool):
    """np.load as float64; a missing or unreadable file ends `tool` with a message naming it."""
    if not os.path.exists(path):
        sys.exit(f"{tool}: {path} is missing")
    try:
        return np.load(path).astype(np.float64)
    except (OSError, ValueError) as e:
        sys.exit(f"{tool}: {path} is not a numeric .npy array ({e})")


def fitted_projections(root):
    """(method, directory) of every projection of the root that has its matrix.npy, in METHODS' order."""
    out = []
    for m in METHODS:
        d = os.path.join(root, "features", m)
        if os.path.exists(os.path.join(d, "matrix.npy")):
            out.append((m, d))
    return out

"""tools/results/feature_spectrum.py on a hidden layer built with exactly uncorrelated columns of
known sample variances (1, 0.1, 1e-4, 1e-5), so that the eigen-directions are the axes and each
feature's share is hand-computed; and the refusals.

    feature_spectrum_test.py TOOLS_RESULTS_DIR SCRATCH_DIR
"""
import os
import shutil
import subprocess
import sys

import numpy as np

tool = os.path.join(sys.argv[1], "feature_spectrum.py")
scratch = sys.argv[2]
shutil.rmtree(scratch, ignore_errors=True)
root = os.path.join(scratch, "root")
for d in ("collect", "features/sfa", "features/pca"):
    os.makedirs(os.path.join(root, d))
n = 500
rng = np.random.default_rng(5)
a = rng.standard_normal((n, 4))
q, _ = np.linalg.qr(a - a.mean(0))  # orthonormal, centred columns: zero sample covariance
variances = np.array([1.0, 0.1, 1e-4, 1e-5])
np.save(os.path.join(root, "collect", "hidden.npy"), q * np.sqrt((n - 1) * variances))
# Floor 2e-3 of the largest (1): the directions of variance 1e-4 and 1e-5 lie below it.
# sfa rows: e3 alone (share 1), e0 + 200 e3 (0.4 / 1.4 = 0.29 below), e1 (0), e0 + 100 e2 (1 / 2 = 0.5).
sfa = np.array([[0, 0, 0, 1], [1, 0, 0, 200], [0, 1, 0, 0], [1, 0, 100, 0]], np.float64)
np.save(os.path.join(root, "features", "sfa", "matrix.npy"), sfa)
# pca rows: e0, e1 and a dead row (no variance: left out).
np.save(os.path.join(root, "features", "pca", "matrix.npy"), np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]], float))


def run(*args):
    return subprocess.run(["/usr/bin/python3", tool, *args], capture_output=True, text=True)


r = run(root)
assert r.returncode == 0, r.stderr
out = r.stdout
assert "4 eigenvalues above 1e-10 x the largest, 2 above 0.002 x the largest" in out, out
# shares 1, 0.2857, 0, 0.5: median 0.39, mean 0.45; one feature above one half (0.5 is not above it).
assert "| sfa | 4 of 4 | 0.39 / 0.45 | 1 | 1.00 0.29 0.00 0.50 |" in out, out
assert "| pca | 2 of 3 | 0.00 / 0.00 | 0 | 0.00 0.00 - |" in out, out
# A floor of 0.5 puts the 0.1 direction below as well: e1's share becomes 1.
r = run(root, "--floor", "0.5")
assert r.returncode == 0 and "| sfa | 4 of 4 | 0.75 / 0.70 | 2 | 1.00 0.29 1.00 0.50 |" in r.stdout, r.stdout

for bad, text in ((["--floor", "0"], "--floor 0"), (["--floor", "1.5"], "--floor 1.5")):
    r = run(root, *bad)
    assert r.returncode != 0 and text in r.stderr, r.stderr
np.save(os.path.join(root, "features", "pca", "matrix.npy"), np.zeros((2, 5)))
r = run(root)
assert r.returncode != 0 and "not k x 4" in r.stderr, r.stderr
shutil.rmtree(os.path.join(root, "features"))
r = run(root)
assert r.returncode != 0 and "holds none of" in r.stderr, r.stderr
r = run(os.path.join(scratch, "nowhere"))
assert r.returncode != 0 and "hidden.npy is missing" in r.stderr, r.stderr
print("feature_spectrum.py: every check passed")

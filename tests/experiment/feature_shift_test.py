"""tools/results/feature_shift.py on hand-made data: a new task that doubles one component's
spread and quadruples another's gives sd ratios 2 and 4 exactly (the same rows, scaled), the
rest 1; a projection with a dead row has it left out and says so; and the refusals.

    feature_shift_test.py TOOLS_RESULTS_DIR SCRATCH_DIR
"""
import os
import shutil
import subprocess
import sys

import numpy as np

tool = os.path.join(sys.argv[1], "feature_shift.py")
scratch = sys.argv[2]
shutil.rmtree(scratch, ignore_errors=True)
root, other = os.path.join(scratch, "root"), os.path.join(scratch, "secondary")
for d in (os.path.join(root, "collect"), os.path.join(root, "features", "pca"), os.path.join(root, "features", "incsfa"),
          other):
    os.makedirs(d)
rng = np.random.default_rng(3)
fitted = rng.standard_normal((2000, 6))
fitted -= fitted.mean(0)  # centred: scaling a column moves no mean
np.save(os.path.join(root, "collect", "hidden.npy"), fitted.astype(np.float32))
np.save(os.path.join(other, "hidden.npy"), (fitted * np.array([2, 1, 1, 4, 1, 1])).astype(np.float32))
np.save(os.path.join(root, "features", "pca", "matrix.npy"), np.eye(6)[:4].astype(np.float32))
np.save(os.path.join(root, "features", "pca", "mean.npy"), np.zeros(6, np.float32))
dead = np.zeros((2, 6), np.float32)
dead[0, 1] = 1.0  # row 1 stays zero: a component without spread
np.save(os.path.join(root, "features", "incsfa", "matrix.npy"), dead)
np.save(os.path.join(root, "features", "incsfa", "mean.npy"), np.zeros(6, np.float32))


def run(*args):
    return subprocess.run(["/usr/bin/python3", tool, *args], capture_output=True, text=True)


r = run(root, other)
assert r.returncode == 0, r.stderr
out = r.stdout
lines = {line.split(" | ")[0].lstrip("| "): line for line in out.splitlines() if line.startswith("| ")}
assert "hidden layer (6 units)" in out and "(2000 rows)" in out, out
pca = lines.get("pca")
assert pca is not None and "| 1.50 / 4.00 (1) | 0.00 / 0.00 |" in pca, out  # ratios 2, 1, 1, 4
inc = [v for k, v in lines.items() if k.startswith("incsfa")]
assert inc and "(1 of 2 components without spread left out)" in inc[0] and "| 1.00 / 1.00 (0) |" in inc[0], out
assert "sfa |" not in out.replace("incsfa", ""), out  # no sfa fit in this root: no row

# Refusals, each naming what is wrong.
np.save(os.path.join(scratch, "wide.npy"), np.zeros((10, 7), np.float32))
os.makedirs(os.path.join(scratch, "wide"))
shutil.copy(os.path.join(scratch, "wide.npy"), os.path.join(scratch, "wide", "hidden.npy"))
r = run(root, os.path.join(scratch, "wide"))
assert r.returncode != 0 and "not the same layer" in r.stderr, r.stderr
os.makedirs(os.path.join(scratch, "garbage"))
with open(os.path.join(scratch, "garbage", "hidden.npy"), "wb") as f:
    f.write(b"not an array")
r = run(root, os.path.join(scratch, "garbage"))
assert r.returncode != 0 and "garbage/hidden.npy is not a numeric .npy array" in r.stderr \
    and "Traceback" not in r.stderr, r.stderr
r = run(root, os.path.join(scratch, "nowhere"))
assert r.returncode != 0 and "nowhere/hidden.npy is missing" in r.stderr, r.stderr
shutil.rmtree(os.path.join(root, "features"))
r = run(root, other)
assert r.returncode != 0 and "holds none of" in r.stderr, r.stderr
r = run(root)
assert r.returncode != 0 and "usage" in r.stderr, r.stderr
print("feature_shift.py: every check passed")

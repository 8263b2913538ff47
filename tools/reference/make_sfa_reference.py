#!/usr/bin/python3
"""Golden vectors for tests/features: MDP 3.6 SFANode and scikit-learn PCA on a small dataset.

Run with Debian's interpreter (python3-mdp, python3-sklearn, python3-numpy):
    /usr/bin/python3 tools/reference/make_sfa_reference.py [--out tests/data/features]
The dataset: three trajectories (lengths 300, 250, 350) of D = 24 channels, a random linear
mixture of 6 sinusoids of different frequencies plus noise, one constant channel (a dead
ReLU unit, which makes the covariance singular) and one rectified channel. MDP is trained
with one train() call per trajectory (its derivatives never cross a call) and
MDP 3.6's rank-deficit solvers mis-detect a constant channel (_find_blank_data_idx flags every
column), so MDP is given the data without the dead channel, which changes nothing in the
result (that channel carries no variance) and lets it use its default generalised eigh path;
the C++ side sees all D channels and must drop the dead direction itself.
Outputs (float64 unless noted):
  x.npy (float32, T x D), lengths.npy (int64), sfa_y.npy (T x K), sfa_delta.npy (K),
  pca_y.npy (T x K), pca_var.npy (K)
"""
import argparse
import os

import mdp
import numpy as np
import sklearn
from sklearn.decomposition import PCA

K = 8


def make_data(rng):
    lengths = np.array([300, 250, 350], dtype=np.int64)
    d, n_src = 24, 6
    freqs = np.array([0.004, 0.011, 0.023, 0.041, 0.067, 0.11])
    mix = rng.standard_normal((n_src, d))
    rows = []
    for length in lengths:
        t = np.arange(length, dtype=np.float64)
        phase = rng.uniform(0, 2 * np.pi, n_src)
        src = np.sin(2 * np.pi * freqs[None, :] * t[:, None] + phase[None, :])
        x = src @ mix + 0.05 * rng.standard_normal((length, d))
        x[:, 5] = 1.5                        # dead unit: constant
        x[:, 9] = np.maximum(x[:, 9], 0.0)   # rectified unit
        rows.append(x)
    return np.concatenate(rows).astype(np.float32), lengths


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data", "features"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    x, lengths = make_data(np.random.default_rng(20240605))
    x64 = x.astype(np.float64)

    live = np.array([j for j in range(x.shape[1]) if np.ptp(x64[:, j]) > 0])
    sfa = mdp.nodes.SFANode(output_dim=K)
    start = 0
    for length in lengths:
        sfa.train(x64[start:start + length][:, live])
        start += length
    sfa.stop_training()
    sfa_y = sfa.execute(x64[:, live])

    pca = PCA(n_components=K, svd_solver="full").fit(x64)
    pca_y = pca.transform(x64)

    np.save(os.path.join(args.out, "x.npy"), x)
    np.save(os.path.join(args.out, "lengths.npy"), lengths)
    np.save(os.path.join(args.out, "sfa_y.npy"), sfa_y)
    np.save(os.path.join(args.out, "sfa_delta.npy"), np.asarray(sfa.d, dtype=np.float64))
    np.save(os.path.join(args.out, "pca_y.npy"), pca_y)
    np.save(os.path.join(args.out, "pca_var.npy"), pca.explained_variance_.astype(np.float64))
    print("mdp", mdp.__version__, "sklearn", sklearn.__version__, "live channels", len(live))
    print("delta", sfa.d)
    print("pca var", pca.explained_variance_)


if __name__ == "__main__":
    main()

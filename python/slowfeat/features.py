"""PCA, exact SFA and incremental SFA on numpy arrays (docs/python.md, docs/features.md).

The same code as `slowfeat features fit`: for the same data, options and seed the results
are the same bits.

    proj = slowfeat.features.fit_sfa(X, k=8, lengths=episode_lengths)
    Y = proj.transform(X)                  # (T, 8) float32, slowest feature first
    inc = slowfeat.features.IncSFA(X.shape[1], k=8, seed=1)
    inc.update(X, lengths=episode_lengths)
"""

from ._native import features as _native_features

IncSFA = _native_features.IncSFA
Projection = _native_features.Projection
fit_pca = _native_features.fit_pca
fit_sfa = _native_features.fit_sfa

__all__ = ["IncSFA", "Projection", "fit_pca", "fit_sfa"]

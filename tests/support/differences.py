"""Central differences, the finite-difference oracle the model tests share."""
from __future__ import annotations

import numpy as np

EPS = 1e-6  # central-difference step: truncation ~EPS^2, roundoff ~1e-16 / EPS


def central_difference(f, x, eps=EPS):
    """d f / d x_k for every k by central differences: an array (nv, *f.shape)."""
    x = np.asarray(x, dtype=float)
    out = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = eps
        out.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * eps))
    return np.array(out)

"""drm_reconfiguration_map on both of its kernel paths: the combined mass_jacobians kernel (the
manipulators) and separate M and J kernels (the humanoids, which do not generate it), checked
point by point against drm() and rme()."""
from __future__ import annotations

import numpy as np
import pytest

from bindings import Model, drm, rme

CASES = [
    ("manipulator", "tip2", "tip4", "xy", "xy"),
    ("humanoid_r_toe", "hip_s", "head", "xyz", "xyz"),
    ("humanoid_r_flat", "knee_s", "head", "xz", "xyz"),
]


@pytest.mark.parametrize("name,point_j,point_n,rows_j,rows_n", CASES)
def test_map_matches_pointwise(name, point_j, point_n, rows_j, rows_n):
    m = Model(name)
    rng = np.random.default_rng(3)
    Q = rng.uniform(-0.6, 0.6, (6, m.nv))
    out = m.reconfiguration_map(Q, point_j, point_n, rows_j, rows_n)
    for c, q in enumerate(Q):
        Jj, Jn = m.jacobian(q, point_j, rows_j), m.jacobian(q, point_n, rows_n)
        e, r = drm(m.mass_matrix(q), Jj, Jn), rme(Jj, Jn)
        assert out["rank_drm"][c] == e.rank and out["rank_rme"][c] == r.rank
        np.testing.assert_allclose(out["sv_drm"][c], e.singular_values, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(out["sv_rme"][c], r.singular_values, rtol=1e-12, atol=1e-15)
        assert out["drmm"][c] == pytest.approx(e.measure, rel=1e-12)
        assert out["rmm"][c] == pytest.approx(r.measure, rel=1e-12)

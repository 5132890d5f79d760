"""drm_reconfiguration_map on both of its kernel paths: the combined mass_jacobians kernel (the
manipulators) and separate M and J kernels (the humanoids, which do not generate it), checked
point by point against drm() and rme(); and its fixed-size measures (runtime/map_fixed.c)
against its general ones, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bindings import Model, drm, rme
from codegen.manipulator_model import posture
from conftest import configurations, examples, finite_floats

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


# -- the fixed-size path (runtime/map_fixed.c) against the general path ----------------------------
# nv 4 with two task rows on each point takes the fixed-size path. Asking for the hand's z row
# too (k = 3) takes the general path on the same problem: the planar arm's z row is exactly zero,
# and a zero column changes nothing in the general path's arithmetic (the Jacobi skips its pairs,
# the rank rule drops it, M^-1 0 = 0), so the general path's doubles are the ones the fixed path
# must reproduce bit for bit. Postures: anywhere, and the paper's family at and near its
# singularities (q2 or q4 at 0 or pi, to within 1e-300 .. 1e-4).
_near = st.sampled_from([0.0, 1e-300, -1e-200, 1e-17, -1e-12, 1e-8, 1e-4, np.pi, np.pi - 1e-9, -np.pi + 1e-15])
_family = st.tuples(_near, _near, finite_floats(-1.0, 1.0), st.booleans()).map(
    lambda t: posture(t[0] + (t[2] if t[3] else 0.0), t[1])
)


@examples(60)
@given(
    name=st.sampled_from(["manipulator", "manipulator_paper"]),
    Q=st.lists(st.one_of(configurations(), _family), min_size=1, max_size=6).map(np.array),
    rtol=st.sampled_from([1e-9, 0.0, 0.5, 1e-14]),
)
def test_fixed_path_equals_general_path(name, Q, rtol):
    m = Model(name)
    for q in Q:
        assert np.all(m.jacobian(q, "tip4", "z") == 0.0)
    fixed = m.reconfiguration_map(Q, "tip2", "tip4", "xy", "xy", rtol)
    general = m.reconfiguration_map(Q, "tip2", "tip4", "xy", [0, 1, 2], rtol)
    for key in fixed:
        np.testing.assert_array_equal(fixed[key], general[key], err_msg=key)


@pytest.mark.parametrize("name", ["manipulator", "manipulator_paper"])
def test_fixed_path_equals_general_path_on_the_paper_grid(name):
    # the figures' grid (bench_manipulator's, 1-degree steps: 32 041 postures), where the fixed path
    # runs two configurations packed into SSE2 registers wherever both take the common branches
    vals = np.radians(np.arange(1.0, 180.0))
    q2, q4 = (a.ravel() for a in np.meshgrid(vals, vals, indexing="ij"))
    Q = np.stack([-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4], axis=1)
    m = Model(name)
    fixed = m.reconfiguration_map(Q, "tip2", "tip4", "xy", "xy", 1e-9)
    general = m.reconfiguration_map(Q, "tip2", "tip4", "xy", [0, 1, 2], 1e-9)
    for key in fixed:
        np.testing.assert_array_equal(fixed[key], general[key], err_msg=key)

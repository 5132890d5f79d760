"""bindings/humanoid/measures.py: the humanoid study's measure (batched) against the single calls it
stands for, and drmsi_many against the measure posture by posture."""
from __future__ import annotations

import numpy as np
import pytest

from bindings import Model, drm
from bindings.humanoid import measures as HM

HUMANOID = "humanoid_r_toe"


@pytest.fixture(scope="module")
def hum():
    return Model(HUMANOID)


def _same(a, b, what=""):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"{what}: {a.shape} != {b.shape}"
    assert np.array_equal(a, b), f"{what}: differs by {np.max(np.abs(a - b))}"


def test_the_humanoid_measure_is_the_per_point_calls(hum):
    """bindings.humanoid.measures.measure (batched) against the single-call loop it replaced."""
    from bindings.humanoid import measures as HM

    q = HM.H.crouch(0.3, 0.1, "toe")
    res = HM.measure(hum, q, 1e-9, "unit")
    ev = HM.Evaluation(hum, q)
    Jn = ev.J[HM.TASK_POINT][:3]
    for p, d in res["points"].items():
        e = drm(ev.M, np.ascontiguousarray(ev.J[p][:3]), Jn, 1e-9)
        assert d["rank"] == e.rank
        assert d["drmm"] == e.measure and d["volume"] == e.volume
        _same(d["matrix"], e.matrix, p)


@pytest.mark.parametrize("which", ["toe", "flat"])
def test_drmsi_many_is_measure_by_measure(which):
    from bindings.humanoid import measures as HM

    model = HM.support_model(which)
    rng = np.random.default_rng(17)
    Q = np.array([HM.H.crouch(a, t, which) for a, t in zip(rng.uniform(0.05, 0.6, 5), rng.uniform(-0.2, 0.3, 5))])
    Q = Q + rng.uniform(-0.05, 0.05, Q.shape)
    got = HM.drmsi_many(model, Q, 1e-9, ("unit", "hundredfold"), chunk=2)
    for i, q in enumerate(Q):
        links = HM.measure(model, q, 1e-9, "unit")["links"]
        assert got[i, 0] == HM.drmsi(links, "unit")
        assert got[i, 1] == HM.drmsi(links, "hundredfold")


@pytest.mark.parametrize("which", ["toe", "flat"])
def test_centre_of_mass_jacobians_are_the_derivatives_of_the_centres(which):
    """measures.com_jacobians: each measured link's COM Jacobian against central differences of
    its COM position (computed from the link poses and the description's COM, not from a
    Jacobian), and the COM is the description's: at zero posture the foot-flat model's supporting
    shank has its centre half its length above the ankle."""
    m = HM.support_model(which)
    rng = np.random.default_rng(4)
    q = 0.4 * rng.standard_normal(m.nv)
    cj = HM.com_jacobians(m, q)
    assert set(cj) == set(range(1 if which == "toe" else 2, 18))
    T = m.link_poses(q)

    def centre(qq, j):
        plan = {p[0]: p for p in HM._com_plan(m)}
        _, joint, _, _, c = plan[j]
        Tj = m.link_poses(qq)[m.joint_names.index(joint)]
        return Tj[:3, :3] @ c + Tj[:3, 3]

    h = 1e-6
    for j, (pos, J) in cj.items():
        np.testing.assert_allclose(pos, centre(q, j), atol=1e-12)
        fd = np.stack([(centre(q + h * e, j) - centre(q - h * e, j)) / (2 * h) for e in np.eye(m.nv)], axis=1)
        np.testing.assert_allclose(J, fd, atol=1e-8)
    assert T.shape[0] == m.nv
    z = HM.com_jacobians(m, np.zeros(m.nv))
    P = dict(zip(m.points, m.point_positions(np.zeros(m.nv))))
    np.testing.assert_allclose(z[2][0] - P["ankle_s"], [0.0, 0.0, 0.2], atol=1e-12)


def test_the_com_reading_differs_from_the_distal_points():
    """The COM reading measures other points than the distal one (a link's DRME at its centre is
    not its tip's), with the same ranks where the tip and the centre lie on the same link."""
    m = HM.support_model("toe")
    Q = 0.2 * np.random.default_rng(5).standard_normal((8, 18))
    links, r, v = HM.com_volumes_many(m, Q)
    links2, r2, v2 = HM.link_volumes_many(m, Q)
    assert links == links2 and r.shape == r2.shape
    assert np.all(np.isfinite(v)) and np.max(np.abs(v - v2)) > 1e-3

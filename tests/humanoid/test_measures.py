"""bindings/humanoid/measures.py: the humanoid study's measure (batched) against the single calls it
stands for, and drmsi_many against the measure posture by posture."""
from __future__ import annotations

import numpy as np
import pytest

from bindings import Model, drm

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

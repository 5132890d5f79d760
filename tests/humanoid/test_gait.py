"""bindings/humanoid/gait.py: gait.run, the default walk (the runs the project reports, at the
paper's three gains, meet every invariant of docs/walker.md with real double support; a rerun is
bit-identical; a bounded recording keeps the results), gait_drmsi against the humanoid study's
measure, and gait.run's refusal of bad arguments. (The walker's own oracles: test_walker.py.)"""
from __future__ import annotations

import math

import numpy as np
import pytest

walk = pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait  # noqa: E402
from bindings import Model  # noqa: E402
from bindings.core._drm import lib  # noqa: E402

NV = walk.NV
GAINS = (1100.0, 950.0, 900.0)


# -- the reported runs --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def reported():
    """the default walk at the paper's three gains, as the walking study runs it: 200 steps each
    (the same runs as `python -m bindings.sweep walking`, without the DRMSI sampling; ~12 s)"""
    return {g: gait.run(gain=g, steps=200, progress=False, drmsi_every=0) for g in GAINS}


@pytest.mark.slow
def test_reported_runs_meet_every_invariant(reported):
    for g, r in reported.items():
        inv = r["summary"]["invariants"]
        bad = {k: v for k, v in inv.items() if isinstance(v, dict) and not v["ok"]}
        assert inv["all_ok"], (g, bad)
        assert inv["ledger_residual_J"]["value"] <= 0.05 * inv["ledger_flows_J"]["value"], (g, inv["ledger_residual_J"])


@pytest.mark.slow
def test_reported_runs_have_real_double_support(reported):
    """Both feet carry load for a nonzero time in every step of the walk (no zero-length double
    support): at least two control periods (6 ms) between any two support swaps."""
    for g, r in reported.items():
        s, tr = r["summary"], r["trajectory"]
        assert s["double_support_fraction"] > 0.0, g
        t, ds, sw = tr["t"], tr["ds"], tr["swap_t"]
        dt = np.diff(t, prepend=0.0)
        per_step = [float((dt * ds)[(t > a) & (t <= b)].sum()) for a, b in zip(sw[:-1], sw[1:])]
        assert len(per_step) == s["steps"] - 1, g
        assert min(per_step) >= 2 * 3e-3 - 1e-9, (g, min(per_step))


def test_rerun_is_bit_identical():
    a = gait.run(steps=3, max_time=4, progress=False, drmsi_every=0)
    b = gait.run(steps=3, max_time=4, progress=False, drmsi_every=0)
    for k in ("q", "qd", "force", "energy"):
        assert np.array_equal(a["trajectory"][k], b["trajectory"][k]), k


# -- a bounded recording, the DRMSI ---------------------------------------------------------------------
def test_bounded_recording_keeps_the_results():
    """max_records bounds the recording (every other period dropped when full, the interval
    doubling); steps, stride and the sections come from the exact swap states, so they stay."""
    a = gait.run(steps=4, max_time=6, progress=False, drmsi_every=0)
    b = gait.run(steps=4, max_time=6, progress=False, drmsi_every=0, max_records=64)
    for k in ("steps", "stride_m", "speed_kmh", "limit_cycle_residual", "t_end"):
        assert a["summary"][k] == b["summary"][k], k
    assert len(b["trajectory"]["t"]) <= 64 + 8
    assert b["summary"]["record_every_final"] > 1


def test_gait_drmsi_matches_the_humanoid_study():
    """gait_drmsi's two weightings equal bindings.humanoid.measures.measure's own DRMSI with each
    scheme (flat model with the foot flat, toe model with the heel off), NaN elsewhere."""
    from bindings.humanoid import measures as HS
    rng = np.random.default_rng(5)
    Q = np.array([walk.initial_posture(crouch=c) for c in (0.1, 0.3, 0.2)])
    Q[:, walk.IDX["q1"]:] += 0.05 * rng.standard_normal((3, 18))
    phases = np.array([lib.DRM_WALKER_FLAT, lib.DRM_WALKER_TOE, lib.DRM_WALKER_HEEL])
    both = gait.gait_drmsi(Q, phases, weights="both")
    flat, toe = Model("humanoid_r_flat"), Model("humanoid_r_toe")
    q1 = walk.IDX["q1"]
    for k, sc in enumerate(("unit", "hundredfold")):
        ref = [HS.measure(flat, Q[0, q1 + 1:], HS.DEFAULT_RTOL, sc)["drmsi"],
               HS.measure(toe, Q[1, q1:], HS.DEFAULT_RTOL, sc)["drmsi"]]
        np.testing.assert_allclose(both[:2, k], ref, rtol=1e-12)
        assert np.isnan(both[2, k])
    with pytest.raises(ValueError):
        gait.gait_drmsi(Q, phases, weights="tenfold")


def test_gait_drmsi_is_gait_measure_by_gait_measure():
    from bindings.humanoid import measures as HM
    from bindings.humanoid import gait, walker as walk

    rng = np.random.default_rng(3)
    phases = np.array([p for p in walk.PHASES][:4] * 2)
    q0 = np.zeros(walk.ext_model().nv)
    Q = q0 + rng.uniform(-0.2, 0.2, (len(phases), q0.size))
    got = gait.gait_drmsi(Q, phases, weights="both")
    for i in range(len(Q)):
        r = gait.gait_measure(Q[i], phases[i])
        if r is None:
            assert np.all(np.isnan(got[i]))
        else:
            assert got[i, 0] == HM.drmsi(r["links"], "unit") and got[i, 1] == HM.drmsi(r["links"], "hundredfold")


# -- bad arguments: every one checked before C sees it ---------------------------------------------
@pytest.mark.bad_input
@pytest.mark.parametrize("kw,name", [({"record_every": 0}, "record_every"), ({"max_records": 0}, "max_records"),
                                     ({"steps": 0}, "steps"), ({"steps": 10**7}, "steps"), ({"gain": math.nan}, "gain"),
                                     ({"max_time": -1.0}, "max_time"), ({"drmsi_every": -1}, "drmsi_every"),
                                     ({"crouch": math.nan}, "crouch"), ({"lean_rate": 100.0}, "lean_rate")])
def test_walk_run_refuses_bad_arguments(kw, name):
    with pytest.raises(ValueError, match=name):
        gait.run(progress=False, **kw)

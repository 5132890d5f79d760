"""The walker's work by torque source (drm_walker_state.work_source, gait's work_by_source_J) and the
search's "paper" objective (bindings/humanoid/search.py). Oracles: the walker's own ledger total
(work_tau), numpy on the recorded states for a source alone, and the springs' stored energy."""
from __future__ import annotations

import json

import numpy as np
import pytest

walk = pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait, search  # noqa: E402

ACTUATORS = [k for k in walk.SOURCES if not k.endswith("_spring")]
OFF = {"kp": [0.0, 0.0, 0.0], "amp_f5": 0.0, "amp_w11": 0.0, "amp_f6": 0.0, "amp_f7": 0.0, "k_ankle": 0.0,
       "k_trunk": 0.0}


def _walk(periods: int, **kw):
    w = walk.Walker(**kw)
    w.reset(walk.initial_posture())
    for _ in range(periods):
        w.step()
    return w, w.state()


def test_the_actuator_sources_add_up_to_the_actuators_work():
    """Over the default walk's first 1.5 s (swaps included) the actuator sources' net works sum to
    the ledger's work_tau, every source's absolute work is at least its net work, and the 4dof
    model's balance feedback (no roll coordinate) does nothing."""
    _, s = _walk(500)
    assert s["steps"] >= 1
    net, ab = s["work_source"], s["work_source_abs"]
    total = sum(net[k] for k in ACTUATORS)
    assert abs(total - s["work_tau"]) <= 1e-10 * sum(ab.values()), (total, s["work_tau"])
    for k in walk.SOURCES:
        assert ab[k] >= abs(net[k]) - 1e-12
    assert net["balance"] == 0.0 and ab["balance"] == 0.0
    for k in ("task", "hip", "waist", "swing_knee", "swing_ankle", "ankle_spring", "trunk_spring"):
        assert ab[k] > 0.0, k  # every default source is on and moves its joint


def test_a_source_alone_books_all_the_work_and_numpy_agrees():
    """Only the swing-knee torque on (no task gains, no feed-forward, no springs), one time step a
    control period: work_tau is the swing knee's alone, the other sources book exactly nothing, and
    the swing knee's work recomputed from the recorded states, h tau (v + v+) / 2 summed, agrees."""
    w = walk.Walker(**dict(OFF, amp_f6=25.0, substeps=1))
    w.reset(walk.initial_posture())
    knee = walk.IDX["q6"]
    h = w.params.dt_control
    oracle, prev = 0.0, w.state()
    for _ in range(120):
        w.step()
        s = w.state()
        assert s["steps"] == prev["steps"]  # no swap: the coordinates keep their meaning
        # the torque a period held is sampled at its start: the state after it reports it
        oracle += h * s["tau"][knee] * 0.5 * (prev["qd"][knee] + s["qd"][knee])
        prev = s
    net = s["work_source"]
    assert abs(net["swing_knee"] - s["work_tau"]) <= 1e-12 * abs(s["work_tau"]) and abs(s["work_tau"]) > 1e-3
    assert all(net[k] == 0.0 for k in walk.SOURCES if k != "swing_knee")
    assert abs(oracle - net["swing_knee"]) <= 1e-9 * abs(net["swing_knee"]), (oracle, net["swing_knee"])


def _spring_residual(dt: float, T: float = 0.3):
    """|the trunk spring's net work + the change of its stored energy| over a fall with the spring alone"""
    k = 117.0
    w = walk.Walker(**dict(OFF, k_trunk=k, dt_control=dt, substeps=1))
    q0 = walk.initial_posture()
    q0[walk.IDX["q9"]] = 0.3
    w.reset(q0)
    for _ in range(int(round(T / dt))):
        w.step()
    s = w.state()
    t9 = walk.IDX["q9"]
    stored = 0.5 * k * (s["q"][t9] ** 2 - q0[t9] ** 2)
    return abs(s["work_source"]["trunk_spring"] + stored), s["work_source_abs"]["trunk_spring"]


def test_a_springs_work_is_its_stored_energy_lost_at_first_order():
    """The trunk spring's net work is minus the change of its stored energy, 1/2 k q9^2, up to the
    integrator's first-order error: the residual halves with the step."""
    r1, a1 = _spring_residual(2e-3)
    r2, _ = _spring_residual(1e-3)
    assert a1 > 1.0
    assert r2 < 0.6 * r1, (r1, r2)


def test_the_summary_reports_the_added_mechanisms_share():
    r = gait.run(steps=3, max_time=5.0, progress=False, drmsi_every=0, record_every=50)
    w = r["summary"]["work_by_source_J"]
    assert set(w["net"]) == set(walk.SOURCES) and 0.0 < w["added_share"] < 1.0
    assert w["added_abs"] == pytest.approx(sum(w["abs"][k] for k in walk.ADDED), rel=1e-12)
    off = gait.run(steps=3, max_time=5.0, progress=False, drmsi_every=0, record_every=50,
                   **{k: v for m in search.MECHANISMS.values() for k, v in m.items()})
    assert off["summary"]["work_by_source_J"]["added_abs"] == 0.0
    assert off["summary"]["work_by_source_J"]["added_share"] == 0.0


def test_the_paper_objective():
    """The penalty is 0 at the paper's stride and speed with nothing added, grows with each
    distance; the defaults as a point run the walker's defaults; a switch turns its mechanism off."""
    assert search.paper_penalty(0.43, 2.15, 0.0, 0) == 0.0
    assert search.paper_penalty(0.215, 2.15, 0.0, 0) == pytest.approx(0.5)
    assert search.paper_penalty(0.43, 4.3, 0.0, 0) == pytest.approx(1.0)
    assert search.paper_penalty(0.43, 2.15, 0.2, 2) == pytest.approx(0.2 * search.PAPER_WEIGHTS["added_share"]
                                                                     + 2 * search.PAPER_WEIGHTS["mechanism"])
    assert search.paper_penalty(None, 2.15, 0.0, 0) is None
    x = search.default_point("paper")
    assert set(x) == set(search.space("paper")) and search.mechanisms_on(x) == 4
    kw = search.run_kwargs(x, 1100.0)
    for k in ("target_lead", "v_d", "head_z", "amp_f6", "amp_f7", "k_ankle", "k_trunk"):
        assert kw[k] == walk.DEFAULTS[k], k
    assert kw["lower"]["q1"] == walk.DEFAULTS["lower"]["q1"]
    x["ankle_spring_on"] = 0
    assert search.run_kwargs(x, 1100.0)["k_ankle"] == 0.0 and search.mechanisms_on(x) == 3
    with pytest.raises(ValueError, match="objective"):
        search.space("stride")


def test_the_paper_search_from_the_defaults_writes_its_columns(tmp_path, capsys):
    """A short "paper" search from the defaults: trial 0 is the defaults' walk, and the table holds
    the stride, speed, added share and penalty of each trial."""
    from bindings import walk_search
    rc = walk_search.main(["--objective", "paper", "--start", "defaults", "--trials", "0", "--refine", "2",
                           "--duration", "3", "--gains", "1100", "--workers", "1", "--no-progress",
                           "--out", str(tmp_path / "s")])
    assert rc == 0
    best = json.loads((tmp_path / "s" / "best.json").read_text())
    assert best["meta"]["objective"] == "paper"
    head = (tmp_path / "s" / "search.csv").read_text().splitlines()
    cols = head[0].split(",")
    for c in ("stride_per_gain", "speed_per_gain", "added_share", "mechanisms_on", "penalty", "swing_knee_on"):
        assert c in cols
    row0 = dict(zip(cols, head[1].split(",")))
    assert row0["stage"] == "start" and row0["mechanisms_on"] == "4" and 0 < float(row0["added_share"]) < 1
    assert "What stops a longer step" in (tmp_path / "s" / "search.md").read_text()
    capsys.readouterr()
    rc = walk_search.main(["--limits", str(tmp_path / "s"), "--gains", "1100"])
    out = capsys.readouterr().out
    assert rc == 0 and "What stops a longer step (3 trials)" in out and "rerun at K_z = 1100" in out
    rows = search.read_rows(tmp_path / "s" / "search.csv")
    assert rows[0]["point"] == search.default_point("paper") and rows[0]["walked"] in (True, False)


def test_stride_limits_reads_the_trials():
    rows = [{"trial": 0, "walked": True, "stride_per_gain": "0.150/0.140/-", "steps_per_gain": "30/30/30",
             "fall_reasons": "-/-/-", "stop_approach_rad": -0.2, "slip_fraction": 0.01, "friction_ratio": 0.5},
            {"trial": 1, "walked": False, "stride_per_gain": "0.300/0.100/-", "steps_per_gain": "5/2/1",
             "fall_reasons": "collapse/collapse/-", "stop_approach_rad": 0.001, "slip_fraction": 0.2,
             "friction_ratio": 1.0},
            {"trial": 2, "walked": True, "stride_per_gain": "0.260/0.270/0.280", "steps_per_gain": "30/30/30",
             "fall_reasons": "-/-/-", "stop_approach_rad": -0.1, "slip_fraction": 0.0, "friction_ratio": 0.9}]
    text = "\n".join(search.stride_limits(rows))
    assert "walked at every gain: 2" in text and "0.260 m (trial 2" in text
    assert "at some gain: 2, of which walked at every gain: 1" in text
    assert "collapse 2" in text and "- 4" in text
    assert "1 of 2 reached a stop" in text and "friction at its cone" in text and ": 1 of 2" in text

"""Oracles for runtime/walker.c (the hybrid walking simulator), through bindings.walk."""
from __future__ import annotations

import numpy as np
import pytest

walk = pytest.importorskip("bindings.walk")
from bindings.api import Model  # noqa: E402
from bindings._drm import ffi, lib  # noqa: E402

MU = 0.7
M_EXT = Model(walk.MODEL)


def make(**kw):
    w = walk.Walker(**kw)
    w.reset(walk.initial_posture())
    return w


def kinetic(q, qd):
    return 0.5 * qd @ M_EXT.mass_matrix(q) @ qd


def run_periods(w, n):
    out = []
    for _ in range(n):
        w.step()
        s = w.state()
        out.append((s, w.world_points()))
        if s["fell"]:
            break
    return out


def test_supporting_toe_stays_put_while_sticking():
    w = make()
    p0 = w.world_points()
    rows = run_periods(w, 150)
    assert not rows[-1][0]["fell"]
    for s, P in rows:
        if s["mode"] in (0, 1):
            assert np.max(np.abs(P["ball_s"] - p0["ball_s"])) <= 1e-9
            assert np.max(np.abs(P["toe_s"] - p0["toe_s"])) <= 1e-9
        if s["mode"] == 0:
            assert np.max(np.abs(P["heel_s"] - p0["heel_s"])) <= 1e-9


def test_constraint_forces_respect_each_state():
    for mu in (MU, 0.02):  # a slippery floor makes the foot slip
        w = make(mu=mu)
        modes = set()
        for s, _ in run_periods(w, 120):
            if s["fell"]:
                break
            lam = s["lambda"]
            modes.add(s["mode"])
            fn, ft = lam[2], np.hypot(lam[0], lam[1])
            assert fn >= -1e-9, "normal force pulls"
            if s["mode"] in (0, 1):
                assert ft <= mu * fn + 1e-6, "outside the friction cone while sticking"
            else:
                assert abs(ft - mu * fn) <= 1e-6 * max(1.0, fn), "slip friction is not mu f_n"
                v = s["qd"][:2]
                if np.hypot(*v) > 1e-9:
                    assert lam[:2] @ v <= 0.0, "friction does not oppose the slip"
            if s["mode"] in (0, 2):
                assert lam[3] <= 1e-9, "the heel would have to pull the foot down"
        if mu < 0.1:
            assert modes & {2, 3}, "no slip on a floor with mu = 0.02"


def test_heel_impact_stops_heel_and_loses_energy():
    q = walk.initial_posture()
    rng = np.random.default_rng(1)
    qd = np.zeros(21)
    qd[3:] = 0.5 * rng.standard_normal(18)
    for mode in (0, 1, 3):
        w = walk.Walker()
        w.reset(q, qd, mode=mode)
        s0 = w.state()
        w.impact("heel_f", 7)
        s1 = w.state()
        J = M_EXT.jacobian(s1["q"], "heel_f")[:3]
        assert np.max(np.abs(J @ s1["qd"])) < 1e-9
        assert kinetic(s1["q"], s1["qd"]) <= kinetic(s0["q"], s0["qd"]) + 1e-12
        assert s1["impact_loss"] >= -1e-12


# (integrator, order): RK4's error falls ~16x per halving, semi-implicit Euler's ~2x
@pytest.mark.parametrize("integrator,order", [(0, 4), (1, 1)], ids=["rk4", "euler"])
@pytest.mark.parametrize("mode,q1", [(0, 0.0), (1, 0.0), (3, 0.0), (1, -0.45)],
                         ids=["flat", "toe", "slip_toe", "toe_stop"])
def test_energy_balance_converges(mode, q1, integrator, order):
    """E(T) - E(0) = W_tau - W_damp + W_fric over a continuous phase, error shrinking with h at
    the integrator's order; toe_stop starts with the heel lifted beyond the toe joint's range
    (q1 < toe_min), where the stop's spring energy must be part of E."""
    q = walk.initial_posture()
    q[walk.IDX["q1"]] = q1
    rng = np.random.default_rng(2)
    qd = np.zeros(21)
    qd[3:] = 0.2 * rng.standard_normal(18)
    if mode == 3:
        qd[0] = 0.1  # already slipping forward
    errs = []
    for n in (250, 500):
        w = walk.Walker(mu=0.3, integrator=integrator)
        w.reset(q, qd, mode=mode)
        s0 = w.state()
        tau = s0["tau"]
        w.integrate_fixed(tau, 0.02, n)
        s1 = w.state()
        assert s1["mode"] == mode
        err = (s1["energy"] - s0["energy"]) - (s1["work_tau"] - s1["work_damp"] + s1["work_fric"])
        errs.append(abs(err))
        scale = abs(s1["energy"] - s0["energy"]) + abs(s1["work_tau"]) + s1["work_damp"] + abs(s1["work_fric"])
    if order == 4:
        assert errs[1] < 1e-6
        assert errs[1] < errs[0] / 4 or errs[1] < 1e-10
    else:
        assert errs[1] < 1e-3 * scale  # 0.02 s in 500 steps, first order
        assert 1.8 < errs[0] / errs[1] < 2.2


def test_waist_angle_is_a_symmetry():
    """Turning the waist link about the hip axis it shares with q4, q5 and q9 (WAIST_MODE) changes
    no term of the dynamics, no named point and no Jacobian: the Poincare section may drop it.
    A direction that is not the symmetry (q4 alone) changes them (the test can fail)."""
    rng = np.random.default_rng(11)
    for _ in range(4):
        q, qd = rng.uniform(-1, 1, 21), rng.uniform(-1, 1, 21)
        d = rng.uniform(-3, 3)
        for v, same in ((walk.WAIST_MODE, True), (np.eye(21)[walk.IDX["q4"]], False)):
            q2 = q + d * v
            diffs = [np.max(np.abs(M_EXT.mass_matrix(q2) - M_EXT.mass_matrix(q))),
                     np.max(np.abs(M_EXT.bias(q2, qd) - M_EXT.bias(q, qd))),
                     np.max(np.abs(M_EXT.gravity(q2) - M_EXT.gravity(q))),
                     np.max(np.abs(M_EXT.point_positions(q2) - M_EXT.point_positions(q))),
                     np.max(np.abs(M_EXT.jacobians(q2) - M_EXT.jacobians(q)))]
            if same:
                assert max(diffs) < 1e-11, diffs
                a, b = walk.poincare_section(q, qd), walk.poincare_section(q2, qd)
                assert a.shape == (39,) and np.max(np.abs(a - b)) < 1e-12
            else:
                assert max(diffs) > 1e-3


def test_rerun_is_bit_identical():
    def trace():
        w = make()
        return np.array([np.concatenate([s["q"], s["qd"], s["lambda"]]) for s, _ in run_periods(w, 80)])

    a, b = trace(), trace()
    assert a.shape == b.shape and np.array_equal(a, b)


def test_swap_map_preserves_every_point():
    """The support swap (permutation + mirror) puts every point where it was, names swapped."""
    names = walk.NAMES
    i = {n: k for k, n in enumerate(names)}
    q = walk.initial_posture()
    q[i["q5"]], q[i["q6"]], q[i["q7"]] = 0.3, 0.2, -0.1
    pitch = -q[i["q1"]] - q[i["q2"]] - q[i["q3"]] + q[i["q4"]] - q[i["q5"]] + q[i["q6"]] + q[i["q7"]]
    q[i["q8"]] = -pitch
    q[i["q10"]], q[i["q11"]] = 0.05, -0.1
    w = walk.Walker()
    qn, qdn = np.zeros(21), np.zeros(21)
    lib.drm_walker_swap_map(w.w, ffi.from_buffer("double[]", q), ffi.from_buffer("double[]", np.zeros(21)),
                            ffi.from_buffer("double[]", qn), ffi.from_buffer("double[]", qdn))
    P_old = dict(zip(M_EXT.points, M_EXT.point_positions(q)))
    P_new = dict(zip(M_EXT.points, M_EXT.point_positions(qn) * np.array([1.0, -1.0, 1.0])))
    sw = lambda p: p[:-2] + ("_f" if p.endswith("_s") else "_s") if p[-2:] in ("_s", "_f") else p
    for p in M_EXT.points:
        assert np.max(np.abs(P_new[sw(p)] - P_old[p])) < 1e-12, p


def test_swap_map_preserves_every_link_velocity():
    """With the landing foot at rest (as after the foot-flat impact), the swap keeps every point's
    linear velocity and every link's angular velocity, mirrored (y -> -y; an angular velocity is a
    pseudo-vector: (wx, wy, wz) -> (-wx, wy, -wz)), names swapped."""
    names = walk.NAMES
    i = {n: k for k, n in enumerate(names)}
    rng = np.random.default_rng(7)
    q = walk.initial_posture()
    q[i["q5"]], q[i["q6"]], q[i["q7"]] = 0.3, 0.2, -0.1
    pitch = -q[i["q1"]] - q[i["q2"]] - q[i["q3"]] + q[i["q4"]] - q[i["q5"]] + q[i["q6"]] + q[i["q7"]]
    q[i["q8"]] = -pitch
    q[i["q10"]], q[i["q11"]] = 0.05, -0.1
    qd = np.zeros(21)
    qd[4:] = rng.standard_normal(17)  # root locked (foot flat), every joint moving
    # the landing foot at rest: project qd onto the null space of its points' Jacobians
    C = np.vstack([M_EXT.jacobian(q, p) for p in ("heel_f", "ball_f", "toe_f")])[:, 4:]
    U, S, Vt = np.linalg.svd(C)
    N = Vt[np.sum(S > 1e-10 * S[0]):].T
    qd[4:] = N @ (N.T @ qd[4:])
    assert np.linalg.norm(qd) > 1.0
    w = walk.Walker()
    qn, qdn = np.zeros(21), np.zeros(21)
    _ = lib.drm_walker_swap_map(w.w, ffi.from_buffer("double[]", q), ffi.from_buffer("double[]", qd),
                                ffi.from_buffer("double[]", qn), ffi.from_buffer("double[]", qdn))
    sw = lambda p: p[:-2] + ("_f" if p.endswith("_s") else "_s") if p[-2:] in ("_s", "_f") else p
    mirror_lin = np.array([1.0, -1.0, 1.0])
    mirror_ang = np.array([-1.0, 1.0, -1.0])
    # a joint's point sits on the link after it, which is a different body once the tree is
    # re-rooted (ankle_s is on the shank, ankle_f on the foot): compare angular velocities only
    # where both points are on the same physical link
    from codegen import humanoid_model as H
    link = {pt.name: pt.link for pt in H.build("right", "extended").points}
    checked = 0
    for p in M_EXT.points:
        v_old = M_EXT.jacobian(q, p) @ qd
        v_new = M_EXT.jacobian(qn, sw(p)) @ qdn
        scale = max(1.0, np.max(np.abs(v_old)))
        assert np.max(np.abs(v_new[:3] * mirror_lin - v_old[:3])) < 1e-12 * scale, p
        if sw(link[p]) == link[sw(p)]:
            assert np.max(np.abs(v_new[3:] * mirror_ang - v_old[3:])) < 1e-12 * scale, p
            checked += 1
    assert checked >= 14  # head, neck, trunk, arms, feet and toes


def _cli_summary(tmp_path, extra):
    import json
    import math
    rc = walk.main(["--gain", "1100", "--out", str(tmp_path), "--no-figures", "--no-progress"] + extra)
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    for k in ("steps", "fell", "fall", "stride_m", "speed_kmh", "limit_cycle_step", "state_sequence", "drmsi_mean"):
        assert k in s, k
    assert isinstance(s["fell"], bool)
    assert math.isfinite(s["drmsi_mean"]) and s["drmsi_mean"] > 0
    return s


def test_walk_cli_reports_a_fall_as_a_result(tmp_path):
    """With a free toe joint (--k-toe 0) and the first landing rule the model falls: the CLI
    reports the fall with its time and state (never NaN or a trace)."""
    s = _cli_summary(tmp_path, ["--steps", "200", "--k-toe", "0", "--strike-ahead", "0", "--target", "clock",
                                "--no-resync"])
    assert (s["steps"], round(s["fall"]["t"], 3), s["fall"]["state"]) == (2, 3.366, "SLIP_FLAT")  # as before
    assert s["fell"] and s["steps"] < 200
    assert s["fall"]["state"] in ("FLAT", "TOE", "SLIP_FLAT", "SLIP_TOE")
    assert 0.0 < s["fall"]["t"] < 3 * 200 + 5
    assert s["state_sequence"][-1]["event"] in ("liftoff", "collapse", "failure")
    traj = np.load(tmp_path / "trajectory.npz")
    for k in ("t", "q", "qd", "mode", "lambda", "head", "neck", "drmsi"):
        assert np.all(np.isfinite(traj[k])), k


def test_walk_cli_walks_with_the_default_model(tmp_path):
    """The default model (toe joint range, landing rule: docs/walker.md) walks: no fall, the
    steps asked for, a stride and a speed."""
    s = _cli_summary(tmp_path, ["--steps", "12", "--drmsi-every", "50"])
    assert not s["fell"] and s["fall"] is None and s["steps"] == 12
    assert s["stride_m"] > 0.2 and s["speed_kmh"] > 1.0
    traj = np.load(tmp_path / "trajectory.npz")
    for k in ("t", "q", "qd", "mode", "lambda", "head", "neck", "drmsi"):
        assert np.all(np.isfinite(traj[k])), k
    assert traj["q"].shape == (len(traj["t"]), 21)


def test_sweep_walking_writes_the_gain_table(tmp_path):
    import json
    from bindings.sweep import __main__ as sweep
    rc = sweep.main(["walking", "--out", str(tmp_path), "--quiet", "--walking-steps", "2", "--walking-no-figures",
                     "--walking-gains", "1100", "900"])
    assert rc == 0
    d = json.loads((tmp_path / "walking" / "comparison.json").read_text())
    assert [r["gain"] for r in d["rows"]] == [1100.0, 900.0]
    assert d["drmsi_decreases_with_gain"] in (True, False)
    assert d["drmsi_decreases_with_gain_common_window"] in (True, False)
    assert d["drmsi_hundredfold_decreases_with_gain"] in (True, False)
    w = d["common_window_s"]
    assert w == min(r["t_end_s"] for r in d["rows"]) and w > 0
    for r in d["rows"]:
        assert r["drmsi_mean_common"] > 0 and 1.0 < r["head_z_mean_common_m"] < 1.8
        assert r["drmsi_hundredfold_mean"] > r["drmsi_mean"] > 0
    md = (tmp_path / "walking" / "comparison.md").read_text()
    assert "| 1100 |" in md and "| 900 |" in md
    for g in ("1100", "900"):
        assert (tmp_path / "walking" / f"gain_{g}" / "summary.json").exists()


def test_gait_drmsi_weights_match_the_humanoid_study():
    """gait_drmsi's two weightings, from one evaluation, equal bindings.sweep.humanoid.measure's
    own DRMSI with each scheme (flat model in FLAT, toe model in TOE)."""
    from bindings.sweep import humanoid as HS
    rng = np.random.default_rng(5)
    Q = np.array([walk.initial_posture(c) for c in (0.1, 0.3)])
    Q[:, 3:] += 0.05 * rng.standard_normal((2, 18))
    Q[0, 3] = 0.0  # flat: q1 = 0
    modes = np.array([0, 1])
    both = walk.gait_drmsi(Q, modes, weights="both")
    flat, toe = Model("humanoid_r_flat"), Model("humanoid_r_toe")
    for k, sc in enumerate(("unit", "hundredfold")):
        ref = [HS.measure(flat, Q[0, 4:], HS.DEFAULT_RTOL, sc)["drmsi"],
               HS.measure(toe, Q[1, 3:], HS.DEFAULT_RTOL, sc)["drmsi"]]
        np.testing.assert_allclose(both[:, k], ref, rtol=1e-12)
        np.testing.assert_allclose(walk.gait_drmsi(Q, modes, weights=sc), ref, rtol=1e-12)
    with pytest.raises(ValueError):
        walk.gait_drmsi(Q, modes, weights="tenfold")


def test_poincare_limit_cycle_periods():
    """A sequence converging to a 2-cycle is found with period 2 (from the first step whose tail
    stays within tol) and not with period 1; a 1-cycle is found with both."""
    rng = np.random.default_rng(3)
    n = 40
    base = rng.standard_normal((2, 5))
    decay = 10.0 ** -(np.arange(n) / 4.0)  # 1e-3 reached at step 12
    two = np.array([base[k % 2] + decay[k] * rng.uniform(-1, 1, 5) for k in range(n)])
    one = np.array([base[0] + decay[k] * rng.uniform(-1, 1, 5) for k in range(n)])
    assert walk.poincare_limit_cycle(list(two), 1e-3) is None
    k2 = walk.poincare_limit_cycle(list(two), 1e-3, period=2)
    d = np.max(np.abs(two[2:] - two[:-2]), axis=1)
    assert k2 is not None and np.all(d[k2 - 1:] < 1e-3) and d[k2 - 2] >= 1e-3
    k1 = walk.poincare_limit_cycle(list(one), 1e-3)
    assert k1 is not None and walk.poincare_limit_cycle(list(one), 1e-3, period=2) <= k1 + 1
    assert walk.poincare_limit_cycle(list(one[:4]), 1e-3) is None
    with pytest.raises(ValueError):
        walk.poincare_limit_cycle(list(one), 1e-3, period=0)


def _to_first_swaps(w, n):
    """step w until n support swaps; the states right after each period that held one"""
    out = []
    for _ in range(5000):
        w.step()
        s = w.state()
        assert not s["fell"]
        if any(e[0] == "swap" for e in s["events"]):
            out.append(s)
            if len(out) == n:
                return out
    raise AssertionError("no swap")


def test_resync_ends_the_period_at_the_swap_and_records_the_section():
    """With resync_at_swap the period that holds a swap ends at it: the state is then the one
    just after the swap (t == t1, q == q_swap); the next period is a full 3 ms from t1. Without
    it the period runs on, and q_swap still holds the post-swap state, not the period's end."""
    w = make()
    (s,) = _to_first_swaps(w, 1)
    assert s["t"] == s["t1"] and np.array_equal(s["q"], s["q_swap"]) and np.array_equal(s["qd"], s["qd_swap"])
    assert s["mode"] == 0 and s["qd_swap"][walk.IDX["q1"]] == 0.0
    w.step()
    assert abs(w.state()["t"] - (s["t1"] + w.params.dt_control)) < 1e-12
    w = make(resync_at_swap=0)
    (s,) = _to_first_swaps(w, 1)
    assert s["t"] > s["t1"] and not np.array_equal(s["q"], s["q_swap"])


def test_step_target_leads_the_head_by_target_lead():
    """The step target at a reset (and at every swap): x_d - x_head = target_lead, y_d, z_d as
    given; tau = J_h^T K_p dp on the active joints plus eqs. (26)-(27) at t - t1 = 0."""
    kp = [20.0, 290.0, 1100.0]
    for lead in (0.0, 3.8):
        w = make(kp=kp, target_lead=lead)
        s = w.state()
        q = s["q"]
        P = M_EXT.point_positions(q)
        head = P[M_EXT.point_index("head")]
        assert s["x_s"] == pytest.approx(head[0], abs=1e-15)
        J = M_EXT.jacobian(q, "head")[:3]
        dp = np.array([lead, w.params.head_y - head[1], w.params.head_z - head[2]])
        tau = J.T @ (np.array(kp) * dp)
        tau[:4] = 0.0
        tau[walk.IDX["q5"]] += w.params.amp_f5
        np.testing.assert_allclose(s["tau"], tau, rtol=0, atol=1e-9)


def test_a_step_depends_only_on_the_state_after_its_swap():
    """The Poincare section is a true map with the step target and resync: a fresh walker reset
    at the post-swap state (t = t1 = 0, a different clock) reaches the same next post-swap state.
    With the clock target it does not (the target's lag is a state the section does not hold)."""
    for kw, same in (({}, True), ({"target_mode": 0, "resync_at_swap": 0}, False)):
        w = make(**kw)
        a, b = _to_first_swaps(w, 3)[1:]
        w2 = walk.Walker(**kw)
        w2.reset(a["q_swap"], a["qd_swap"], mode=0, side=a["side"])
        (c,) = _to_first_swaps(w2, 1)
        gap = np.max(np.abs(walk.poincare_section(b["q_swap"], b["qd_swap"]) -
                            walk.poincare_section(c["q_swap"], c["qd_swap"])))
        assert (gap < 1e-6) == same, (kw, gap)
        if same:
            assert abs((b["t1"] - a["t1"]) - c["t1"]) < 1e-9


def test_default_gait_converges_to_a_limit_cycle():
    """K_p = diag(20, 290, 1100), 200 steps, the default model: the post-swap sections contract
    (the gap shrinks by 1e3 over the run) and the 1e-3 test finds a limit-cycle step."""
    r = walk.run(gain=1100, steps=200, progress=False, drmsi_every=0, record_every=1000)
    s = r["summary"]
    assert s["steps"] == 200 and not s["fell"]
    assert s["limit_cycle_step"] is not None and s["limit_cycle_step"] < 200
    assert s["limit_cycle_residual"] < 1e-3


def test_record_every_thins_the_trajectory_not_the_results():
    """run(record_every=N) keeps every Nth period; stride, speed and the sections come from the
    exact swap states, so they do not change."""
    a = walk.run(gain=1100, steps=6, progress=False, drmsi_every=0)
    b = walk.run(gain=1100, steps=6, progress=False, drmsi_every=0, record_every=7)
    for k in ("steps", "stride_m", "speed_kmh", "limit_cycle_residual", "t_end"):
        assert a["summary"][k] == b["summary"][k], k
    n = len(a["trajectory"]["t"])
    assert len(b["trajectory"]["t"]) in (-(-n // 7), -(-n // 7) + 1)
    np.testing.assert_array_equal(b["trajectory"]["q"][1], a["trajectory"]["q"][7])

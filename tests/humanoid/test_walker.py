"""bindings/humanoid/walker.py: oracles for runtime/walker.c (the time-stepping walking simulator).

The invariants (docs/walker.md, "Invariants") are shown to fail on deliberately broken simulators
(params.fault); the runs the project reports meet them (tests/humanoid/test_gait.py). The oracles are the model's own kernels (M, the COM, point positions and
Jacobians: bindings.Model), numpy and finite differences in h, never the walker's own code."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

walk = pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait  # noqa: E402
from bindings import Model  # noqa: E402
from bindings.core._drm import ffi, lib  # noqa: E402

M_EXT = Model(walk.MODEL)
NV = walk.NV
GAINS = (1100.0, 950.0, 900.0)


def make(**kw):
    w = walk.Walker(**kw)
    w.reset(walk.initial_posture())
    return w


def random_state(rng, scale_q=0.4, scale_qd=1.0):
    q = walk.initial_posture()
    q[walk.ROOT[:3]] += 0.1 * rng.standard_normal(3)
    q += scale_q * rng.uniform(-1, 1, NV) * (np.arange(NV) >= 3)
    qd = scale_qd * rng.standard_normal(NV)
    return q, qd


# -- the support swap is a relabelling --------------------------------------------------------------
def test_swap_moves_no_point_and_keeps_the_energy():
    """At random states (the landing foot anywhere, moving): every named point's true-world
    position and velocity, and the mechanical energy, are the same before and after the swap map
    (names trading roles, _s <-> _f), to 1e-9; by the model's kernels, not the walker's."""
    rng = np.random.default_rng(1)
    w = walk.Walker()
    for _ in range(25):
        q, qd = random_state(rng)
        for side in (0, 1):
            qn, qdn = w.swap_map(q, qd)
            c = walk.swap_continuity(q, qd, side, qn, qdn, 1 - side)
            assert c["position_m"] < 1e-9 and c["velocity_mps"] < 1e-9 and c["energy_J"] < 1e-9, c
            q2, qd2 = w.swap_map(qn, qdn)  # swapping back is the identity
            np.testing.assert_allclose(q2, q, atol=1e-12)
            np.testing.assert_allclose(qd2, qd, atol=1e-12)


def test_the_old_level_snap_is_caught():
    """The swap_snap fault levels the new root (ry = tz = 0) as the old walker did: the
    continuity check must see it (the invariant test can fail)."""
    r = gait.run(steps=3, max_time=10, progress=False, drmsi_every=0, fault="swap_snap")
    inv = r["summary"]["invariants"]
    assert r["summary"]["steps"] >= 1
    assert not inv["swap_position_jump_m"]["ok"] and not inv["all_ok"]
    assert inv["swap_position_jump_m"]["value"] > 1e-4


# -- the floor, impulses, impacts, stops -------------------------------------------------------------
def test_a_missing_floor_for_the_swing_foot_is_caught():
    """With the floating foot's floor switched off (fault no_swing_floor) it sinks: the floor
    invariant fails, while the same start with the floor passes it."""
    bad = gait.run(steps=2, max_time=3, progress=False, drmsi_every=0, fault="no_swing_floor")
    good = gait.run(steps=2, max_time=3, progress=False, drmsi_every=0)
    assert not bad["summary"]["invariants"]["floor_min_z_m"]["ok"]
    assert bad["summary"]["invariants"]["floor_min_z_m"]["value"] < -0.01
    assert good["summary"]["invariants"]["floor_min_z_m"]["ok"]


def test_pulling_contacts_are_caught():
    """Bilateral contacts (fault pull) pull at some point of a walk: the impulse-sign invariant
    fails; the real law never gives a negative normal impulse."""
    bad = gait.run(steps=3, max_time=5, progress=False, drmsi_every=0, fault="pull")
    assert not bad["summary"]["invariants"]["min_normal_impulse_Ns"]["ok"]
    assert bad["summary"]["invariants"]["min_normal_impulse_Ns"]["value"] < 0


def test_a_drop_lands_without_penetration_or_energy_gain():
    """Dropped 3 cm with random joint rates under gravity alone: the feet never go 1 mm under the
    floor, no impulse pulls, and no step's impulses add kinetic energy (they take out more than
    2 J in the landing)."""
    rng = np.random.default_rng(4)
    q = walk.initial_posture()
    q[walk.IDX["tz"]] = 0.03
    qd = np.zeros(NV)
    qd[4:] = 0.5 * rng.standard_normal(NV - 4)
    w = walk.Walker()
    w.reset(q, qd)
    w.integrate(np.zeros(NV), 0.4, 400)
    s = w.state()
    assert s["min_foot_z"] > -1e-3
    assert s["min_normal_impulse"] >= 0.0
    assert s["max_step_contact_work"] <= 1e-12
    assert s["work_contact"] < -2.0
    assert s["max_friction_ratio"] <= 1.0 + 1e-9


def test_stops_are_hard():
    """Lifted hard (K_z = 3000) the knees straighten onto their stops (no hyperextension): the
    stop holds to far better than a degree; with the stops off the same walk takes the knees past
    it (the stop is what holds them). The default gait never reaches a stop."""
    on = gait.run(gain=3000, steps=4, max_time=4, progress=False, drmsi_every=0)
    off = gait.run(gain=3000, steps=4, max_time=4, progress=False, drmsi_every=0, limits=0)
    assert any(e["event"] == "stop" for e in on["summary"]["state_sequence"])
    assert on["summary"]["invariants"]["max_stop_overrun_rad"]["value"] < 1e-9
    q3 = np.concatenate([off["trajectory"]["q"][:, walk.IDX["q3"]], off["trajectory"]["q"][:, walk.IDX["q6"]]])
    assert np.min(q3) < -0.01


def test_slip_friction_opposes_the_slip_on_its_cone():
    """On a floor with mu = 0.1 the supporting foot slides; every loaded sliding contact's
    friction lies on the cone (|f_t| = mu f_n, its group's share) and opposes its velocity."""
    w = make(mu=0.1)
    seen = 0
    for _ in range(400):
        w.step()
        s = w.state()
        if s["fell"]:
            break
        for c in range(len(walk.CONTACTS)):
            if s["slip_mask"] & (1 << c) and s["load_mask"] & (1 << c):
                f, v = s["force"][c], s["slip_velocity"][c]
                ft = np.hypot(f[0], f[1])
                assert ft <= 0.1 * f[2] * (1 + 1e-9) + 1e-9
                assert ft >= 0.1 * f[2] * (1 - 1e-6) - 1e-6
                assert f[:2] @ v <= 1e-12
                seen += 1
    assert seen > 10


# -- the contact law ---------------------------------------------------------------------------------
def law(k, W, b, mu):
    n = 2 + k
    p = np.zeros(n)
    Wf = np.ascontiguousarray(np.asarray(W, dtype=float).T)
    st_ = lib.drm_walker_contact_law(k, ffi.from_buffer("double[]", Wf), ffi.from_buffer("double[]", np.asarray(b, float)),
                                     mu, ffi.from_buffer("double[]", p))
    return st_, p


@settings(max_examples=300, deadline=None)
@given(k=st.integers(1, 3), seed=st.integers(0, 2**31), mu=st.floats(0.05, 1.5))
def test_contact_law_is_coulombs(k, seed, mu):
    """A group's answer, for random positive semidefinite W and b: p_n >= 0, u_n >= 0,
    p_n u_n = 0; |p_t| <= mu sum(p_n); sticking inside the cone, friction against the slip on it."""
    rng = np.random.default_rng(seed)
    n = 2 + k
    J = rng.standard_normal((n, 6))
    if rng.random() < 0.5:
        J[1] = 0.0
        J[1, 0] = rng.uniform(0.1, 1)  # a lateral row shared by the whole foot, as on the robot
    W = J @ J.T
    b = rng.standard_normal(n)
    st_, p = law(k, W, b, mu)
    if st_ == lib.DRM_ERR_NO_CONVERGENCE:
        return  # a Painleve-like case with no solution: rare (the C test bounds how rare)
    assert st_ == 0
    u = W @ p + b
    sc = np.abs(b).max()
    pn, un = p[2:], u[2:]
    assert np.all(pn >= 0) and np.all(un >= -1e-9 * sc)
    assert np.all(np.abs(pn * un) <= 1e-9 * sc * (1 + np.abs(pn)))
    pt, ut = np.hypot(*p[:2]), np.hypot(*u[:2])
    assert pt <= mu * pn.sum() * (1 + 1e-12) + 1e-300
    if pt < mu * pn.sum() * (1 - 1e-9):
        assert ut <= 1e-9 * sc
    elif ut > 1e-9 * sc:
        assert p[:2] @ u[:2] <= -(1 - 1e-9) * pt * ut


# -- energy ------------------------------------------------------------------------------------------
def _ledger_residual(h, T=0.3, seed=2):
    """|E(T) - E(0) - (W_tau - W_damp + W_contact)| and the flows, for a drop onto the floor with
    random rates and a fixed random torque, in steps of h"""
    rng = np.random.default_rng(seed)
    q = walk.initial_posture()
    q[walk.IDX["tz"]] = 0.01
    qd = np.zeros(NV)
    qd[4:] = 0.4 * rng.standard_normal(NV - 4)
    tau = np.zeros(NV)
    tau[5:] = 5.0 * rng.standard_normal(NV - 5)
    w = walk.Walker()
    w.reset(q, qd)
    w.integrate(tau, T, int(round(T / h)))
    s = w.state()
    res = (s["energy"] - s["energy0"]) - (s["work_tau"] - s["work_damp"] + s["work_contact"])
    flows = abs(s["work_tau"]) + abs(s["work_damp"]) + abs(s["work_contact"])
    # the energy from the model's kernels, not the walker's
    e_oracle = walk.mechanical_energy(s["q"], s["qd"])
    assert abs(e_oracle - s["energy"]) < 1e-9 * max(1.0, abs(e_oracle))
    assert s["load_mask"] != 0 and s["work_contact"] < 0  # the feet landed, and it took energy out
    return abs(res), flows


def test_energy_ledger_closes_at_first_order():
    """E(T) - E(0) = actuator work - damping loss + contact work (impacts, friction; <= 0), with a
    residual that halves with the step (semi-implicit Euler is first order): checked at h = 1, 0.5,
    0.25 ms, and small against the energy that flowed."""
    r = [_ledger_residual(h) for h in (1e-3, 5e-4, 2.5e-4)]
    res = [x[0] for x in r]
    assert res[2] < 1e-3 * r[2][1]
    assert 1.6 < res[0] / res[1] < 2.5 and 1.6 < res[1] / res[2] < 2.5, res


# -- symmetries and the Poincare map ----------------------------------------------------------------
def test_waist_angle_is_a_symmetry():
    """Turning the waist link about the hip axis it shares with q4, q5 and q9 (WAIST_MODE) changes
    no term of the dynamics, no named point and no Jacobian: the Poincare section may drop it.
    A direction that is not the symmetry (q4 alone) changes them (the test can fail)."""
    rng = np.random.default_rng(11)
    for _ in range(4):
        q, qd = rng.uniform(-1, 1, NV), rng.uniform(-1, 1, NV)
        d = rng.uniform(-3, 3)
        for v, same in ((walk.WAIST_MODE, True), (np.eye(NV)[walk.IDX["q4"]], False)):
            q2 = q + d * v
            diffs = [np.max(np.abs(M_EXT.mass_matrix(q2) - M_EXT.mass_matrix(q))),
                     np.max(np.abs(M_EXT.bias(q2, qd) - M_EXT.bias(q, qd))),
                     np.max(np.abs(M_EXT.gravity(q2) - M_EXT.gravity(q))),
                     np.max(np.abs(M_EXT.point_positions(q2) - M_EXT.point_positions(q))),
                     np.max(np.abs(M_EXT.jacobians(q2) - M_EXT.jacobians(q)))]
            if same:
                assert max(diffs) < 1e-11, diffs
                a, b = (walk.poincare_section(q, qd, cyclic_waist=True),
                        walk.poincare_section(q2, qd, cyclic_waist=True))
                assert np.max(np.abs(a - b)) < 1e-12
                # what turns is the waist link, by d: waist_pitch against the link's own pose
                assert walk.waist_pitch(q2, wrap=False) - walk.waist_pitch(q, wrap=False) == pytest.approx(d)
                for qq in (q, q2):
                    R = M_EXT.link_poses(qq)[walk.IDX["q4"], :3, :3]
                    assert walk.waist_pitch(qq) == pytest.approx(np.arctan2(R[0, 2], R[0, 0]), abs=1e-12)
            else:
                assert max(diffs) > 1e-3


def test_the_trunk_spring_breaks_the_waist_symmetry():
    """With the default trunk spring (-k_trunk q9) the waist's turn changes the spring's energy,
    so it is no symmetry of the walker: the default section keeps it (two states a waist turn
    apart differ) and a walk's limit-cycle test says it does; without the spring it may drop it."""
    assert walk.DEFAULTS["k_trunk"] > 0
    rng = np.random.default_rng(5)
    q, qd = rng.uniform(-1, 1, NV), rng.uniform(-1, 1, NV)
    q2 = q + 0.3 * walk.WAIST_MODE
    assert abs(walk.spring_energy(q2) - walk.spring_energy(q)) > 1e-3
    assert np.max(np.abs(walk.poincare_section(q, qd) - walk.poincare_section(q2, qd))) > 0.1
    assert len(walk.poincare_section(q, qd)) == 2 * NV - 1
    res = gait.run(steps=1, progress=False, drmsi_every=0)
    assert "waist" not in res["summary"]["limit_cycle_test"]
    assert set(res["summary"]["limit_cycle_onsets"]) == {"0.01", "0.001", "0.0001"}
    res = gait.run(steps=1, progress=False, drmsi_every=0, k_trunk=0.0)
    assert "waist" in res["summary"]["limit_cycle_test"]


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


def _swaps(w, n, limit=20000):
    out = []
    for _ in range(limit):
        w.step()
        s = w.state()
        assert not s["fell"]
        if any(e[0] == "swap" for e in s["events"]):
            out.append(s)
            if len(out) == n:
                return out
    raise AssertionError("too few swaps")


def test_resync_ends_the_period_at_the_swap():
    """With resync_at_swap the period that holds a swap ends at it: the state is the one just
    after the swap (t == t1, q == q_swap); the next period is a full control period from t1."""
    w = make()
    (s,) = _swaps(w, 1)
    assert s["t"] == s["t1"] and np.array_equal(s["q"], s["q_swap"]) and np.array_equal(s["qd"], s["qd_swap"])
    w.step()
    assert abs(w.state()["t"] - (s["t1"] + w.params.dt_control)) < 1e-12


def test_step_target_leads_the_head_by_target_lead():
    """The step target at a reset: x_d - x_head = target_lead; tau = J_h^T K_p dp on the actuated
    joints plus eqs. (26)-(27) (and the swing-knee and swing-ankle candidates) at t - t1 = 0."""
    kp = [20.0, 290.0, 1100.0]
    for lead in (0.0, 1.5):
        w = make(kp=kp, target_lead=lead)
        s = w.state()
        q = s["q"]
        head = M_EXT.point_positions(q)[M_EXT.point_index("head")]
        assert s["x_s"] == pytest.approx(head[0], abs=1e-15)
        J = M_EXT.jacobian(q, "head")[:3]
        dp = np.array([lead, w.params.head_y - head[1], w.params.head_z - head[2]])
        tau = J.T @ (np.array(kp) * dp)
        act = np.array([_WM_ACT[i] for i in range(NV)])
        tau[act == 0] = 0.0
        tau[walk.IDX["q5"]] += w.params.amp_f5
        tau[walk.IDX["q6"]] += w.params.amp_f6 * math.cos(w.params.phase_f6)
        tau[walk.IDX["q7"]] += w.params.amp_f7 * math.cos(w.params.phase_f7)
        np.testing.assert_allclose(s["tau"], tau, rtol=0, atol=1e-9)


_WM_ACT = walk.TABLE.actuated


def test_a_step_depends_only_on_the_state_after_its_swap():
    """The Poincare section is a true map with the step target and resync: a fresh walker reset
    at a post-swap state (t = t1 = 0, another clock) reaches the same next post-swap state."""
    w = make()
    a, b = _swaps(w, 3)[1:]
    w2 = walk.Walker()
    w2.reset(a["q_swap"], a["qd_swap"], side=a["side"])
    (c,) = _swaps(w2, 1)
    gap = np.max(np.abs(walk.poincare_section(b["q_swap"], b["qd_swap"]) -
                        walk.poincare_section(c["q_swap"], c["qd_swap"])))
    assert gap < 1e-6, gap


# -- the C's parameter checks -------------------------------------------------------------------------
def test_the_parameter_checks_are_the_c_walkers():
    """PARAM_SPEC is read from the C's table of its checks: at each finite end of every range, and
    just outside it, check_param refuses exactly where drm_walker_init does."""
    import math

    from bindings.core._drm import ffi, lib

    def c_accepts(name, value):
        p = ffi.new("drm_walker_params *")
        lib.drm_walker_default_params(walk.TABLE, p)
        if name == "kp":
            p.kp[2] = value
        else:
            setattr(p, name, type(getattr(p, name))(value))
        n = lib.drm_walker_work_size(walk.TABLE)
        buf, out = ffi.new("double[]", n), ffi.new("drm_walker **")
        return lib.drm_walker_init(buf, n, walk.TABLE, p, out) == lib.DRM_OK

    def py_accepts(name, value):
        try:
            walk.check_param(name, [20.0, 290.0, value] if name == "kp" else value)
        except ValueError:
            return False
        return True

    tried = 0
    for name, spec in walk.PARAM_SPEC.items():
        if spec[0] not in ("real", "int", "vec3"):
            continue
        _, lo, hi, lo_open, hi_open = spec
        step = 1 if spec[0] == "int" else None
        for end, outward in ((lo, -1), (hi, 1)):
            if not math.isfinite(end):
                continue
            beyond = end + outward if step else (math.nextafter(end, outward * math.inf))
            for v in ((int(end), int(beyond)) if step else (end, beyond)):
                assert py_accepts(name, v) == c_accepts(name, v), (name, v)
                tried += 1
    assert tried >= 20


# -- bad arguments: every one checked before C sees it ---------------------------------------------
@pytest.fixture(scope="module")
def walker():
    w = walk.Walker()
    w.reset(walk.initial_posture())
    return w


@pytest.mark.bad_input
@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros(walk.NV, np.float32), np.zeros(walk.NV, bool),
                                 np.full(walk.NV, np.nan), [0.0] * (walk.NV + 1), None, "tau"])
def test_walker_integrate_refuses_a_bad_torque(walker, bad):
    with pytest.raises(ValueError, match="tau"):
        walker.integrate(bad, 1e-3, 1)


@pytest.mark.bad_input
@pytest.mark.parametrize("duration,nsteps", [(0.0, 1), (-1.0, 1), (math.nan, 1), (math.inf, 1), (1e-3, 0),
                                             (1e-3, 2.5), (1e-3, True), (1e-3, 10**9)])
def test_walker_integrate_refuses_bad_times(walker, duration, nsteps):
    with pytest.raises(ValueError, match="duration|nsteps"):
        walker.integrate(np.zeros(walk.NV), duration, nsteps)


@pytest.mark.bad_input
@pytest.mark.parametrize("q,qd,side", [(np.zeros(3), None, 0), (np.zeros(walk.NV, np.float32), None, 0),
                                        (np.zeros(walk.NV, bool), None, 0), (walk.initial_posture(), np.zeros(5), 0),
                                        (walk.initial_posture(), None, 2), (walk.initial_posture(), None, True),
                                        (np.full(walk.NV, np.inf), None, 0)])
def test_walker_reset_refuses_bad_states(walker, q, qd, side):
    with pytest.raises(ValueError, match="q|qd|side"):
        walker.reset(q, qd, side)


@pytest.mark.bad_input
def test_walker_reset_refuses_a_foot_under_the_floor(walker):
    q = walk.initial_posture()
    q[walk.IDX["tz"]] = -0.01
    with pytest.raises(ValueError, match="below the floor"):
        walker.reset(q)


@pytest.mark.bad_input
@pytest.mark.parametrize("kw,name", [({"kp": [1.0]}, "kp"), ({"kp": [1.0, 2.0, "x"]}, "kp"), ({"kp": 3.0}, "kp"),
                                     ({"dt_control": 1e-300}, "dt_control"), ({"dt_control": math.nan}, "dt_control"),
                                     ({"substeps": 0}, "substeps"), ({"substeps": 2.5}, "substeps"),
                                     ({"mu": -0.1}, "mu"), ({"erp": 1.0}, "erp"), ({"swap_rule": "later"}, "swap_rule"),
                                     ({"target_mode": 7}, "target_mode"), ({"limits": 2}, "limits"),
                                     ({"lower": {"q99": 0.0}}, "lower"), ({"lower": {"q3": math.nan}}, "lower"),
                                     ({"lower": {"q3": 3.0}}, "lower"), ({"k_ankle": -1.0}, "k_ankle"),
                                     ({"fault": "oops"}, "fault"), ({"bogus": 1.0}, "bogus"), ({"amp_f5": True}, "amp_f5")])
def test_walker_refuses_bad_parameters(kw, name):
    with pytest.raises(ValueError, match=name):
        walk.Walker(**kw)

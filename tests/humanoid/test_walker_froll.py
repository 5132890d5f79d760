"""The 6dof walker model with an ankle roll joint on each leg (humanoid_r_froll, variant
"free_roll"): the free model plus q2r and q7r; its swap relabelling, the rolls driven by eq. (25)
alone, the invariants and the energy ledger. Its kernels against Pinocchio on its URDF: in
tests/codegen/test_humanoid_model.py (NAMES["free_roll"])."""
from __future__ import annotations

import numpy as np
import pytest

walk = pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait  # noqa: E402
from codegen import humanoid_model as H  # noqa: E402

ROOT = "6dof_ankle_roll"
T = walk.table(ROOT)
NV = T.nv


def random_state(rng, scale_q=0.4, scale_qd=1.0):
    """A random state: the root anywhere near its start, rolled and yawed, every joint moving."""
    q = walk.initial_posture(root=ROOT)
    q[T.root[:3]] += 0.1 * rng.standard_normal(3)
    q += scale_q * rng.uniform(-1, 1, NV) * (np.arange(NV) >= 3)
    qd = scale_qd * rng.standard_normal(NV)
    return q, qd


def test_the_table_is_the_free_model_with_two_ankle_rolls():
    """26 coordinates: the free model's 24 and q2r, q7r, both actuated; the same root and the same
    ten contacts; the swap relabels q2r <-> q7r with the mirror's -1; the 4dof and 6dof choices
    keep their models, and the walking study's roots stay the paper's robot."""
    free = walk.table("6dof")
    assert T.model_name == "humanoid_r_froll" and NV == 26
    assert [n for n in T.names if n not in free.names] == ["q2r", "q7r"]
    assert [T.names[i] for i in T.root] == [free.names[i] for i in free.root]
    assert T.contacts == free.contacts
    a, b = T.idx["q2r"], T.idx["q7r"]
    assert T.c.actuated[a] == 1 and T.c.actuated[b] == 1
    assert (T.c.swap_source[a], T.c.swap_source[b]) == (b, a)
    assert T.c.swap_sign[a] == -1.0 and T.c.swap_sign[b] == -1.0
    # every other coordinate relabels as on the free model, by name
    for n in free.names:
        i, j = T.idx[n], free.idx[n]
        src = T.c.swap_source[i]
        assert (src < 0) == (free.c.swap_source[j] < 0)
        if src >= 0:
            assert T.names[src] == free.names[free.c.swap_source[j]]
        assert T.c.swap_sign[i] == free.c.swap_sign[j]
    assert walk.MODELS["4dof"] == "humanoid_r_ext" and walk.MODELS["6dof"] == "humanoid_r_free"
    assert ROOT in walk.WALKER_MODELS and ROOT not in walk.ROOTS


def test_zero_ankle_roll_is_the_free_model():
    """With q2r = q7r = 0 (at any rate of the others) M, g, h, every point and its Jacobian are the
    free model's on the shared coordinates; with the rolls turned they are not."""
    fr, free = walk.ext_model(ROOT), walk.ext_model("6dof")
    names = list(walk.table("6dof").names)
    ie = [T.idx[n] for n in names]
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = rng.uniform(-0.5, 0.5, free.nv)
        qd = rng.uniform(-2.0, 2.0, free.nv)
        qr, qdr = np.zeros(NV), np.zeros(NV)
        qr[ie], qdr[ie] = q, qd
        np.testing.assert_allclose(fr.mass_matrix(qr)[np.ix_(ie, ie)], free.mass_matrix(q), atol=1e-11)
        np.testing.assert_allclose(fr.gravity(qr)[ie], free.gravity(q), atol=1e-10)
        np.testing.assert_allclose(fr.bias(qr, qdr)[ie], free.bias(q, qd), atol=1e-10)
        np.testing.assert_allclose(fr.point_positions(qr), free.point_positions(q), atol=1e-12)
        np.testing.assert_allclose(fr.jacobians(qr)[:, :, ie], free.jacobians(q), atol=1e-11)
        qr[T.idx["q2r"]] = 0.1
        assert np.max(np.abs(fr.point_positions(qr) - free.point_positions(q))) > 1e-3


def test_swap_moves_no_point_and_swapping_back_is_identity():
    """At random states, ankle rolls included, the swap map moves no named point, changes no
    velocity and no energy, to 1e-9, by the model's kernels; swapping back is the identity."""
    rng = np.random.default_rng(12)
    w = walk.Walker(root=ROOT)
    for _ in range(25):
        q, qd = random_state(rng)
        for side in (0, 1):
            qn, qdn = w.swap_map(q, qd)
            c = walk.swap_continuity(q, qd, side, qn, qdn, 1 - side, root=ROOT)
            assert c["position_m"] < 1e-9 and c["velocity_mps"] < 1e-9 and c["energy_J"] < 1e-9, c
            q2, qd2 = w.swap_map(qn, qdn)
            np.testing.assert_allclose(q2, q, atol=1e-11)
            np.testing.assert_allclose(qd2, qd, atol=1e-11)


def test_the_ankle_rolls_take_the_task_torque_only():
    """The ankle rolls have no law of their own: eq. (25)'s J_h^T K_p dp drives them. With a
    lateral head error the supporting roll q2r gets a torque (the head moves with it); the
    floating roll q7r moves only its foot (J_h's column is zero) and gets none."""
    q = walk.initial_posture(root=ROOT)
    w = walk.Walker(root=ROOT, head_y=0.1)
    w.reset(q)
    w.step()
    tau = w.state()["tau"]
    assert abs(tau[T.idx["q2r"]]) > 1.0
    assert tau[T.idx["q7r"]] == 0.0


def test_a_short_walk_meets_every_invariant():
    """The paper's controller on the model, to its fall or 3 steps: every invariant met, the
    energy ledger closing to first order against its flows."""
    r = gait.run(steps=3, max_time=6, progress=False, drmsi_every=0, root=ROOT)
    s = r["summary"]
    inv = s["invariants"]
    assert inv["all_ok"], {k: v for k, v in inv.items() if isinstance(v, dict) and not v["ok"]}
    assert abs(inv["ledger_residual_J"]["value"]) < 0.05 * inv["ledger_flows_J"]["value"]
    assert s["root"] == ROOT and s["model"] == "humanoid_r_froll"


def _ledger_residual(h, T_end=0.3, seed=2):
    """|E(T) - E(0) - (W_tau - W_damp + W_contact)| and the flows for a drop onto the floor with
    random rates and a fixed random torque (the ankle rolls' too), in steps of h."""
    rng = np.random.default_rng(seed)
    q = walk.initial_posture(root=ROOT)
    q[T.idx["tz"]] = 0.01
    qd = np.zeros(NV)
    qd[6:] = 0.4 * rng.standard_normal(NV - 6)
    tau = np.zeros(NV)
    tau[7:] = 5.0 * rng.standard_normal(NV - 7)
    w = walk.Walker(root=ROOT)
    w.reset(q, qd)
    w.integrate(tau, T_end, int(round(T_end / h)))
    s = w.state()
    e_oracle = walk.mechanical_energy(s["q"], s["qd"], root=ROOT)
    assert abs(e_oracle - s["energy"]) < 1e-9 * max(1.0, abs(e_oracle))
    assert s["load_mask"] != 0 and s["work_contact"] < 0
    assert s["min_normal_impulse"] >= 0.0 and s["max_step_contact_work"] <= 1e-12 and s["min_foot_z"] > -1e-3
    res = (s["energy"] - s["energy0"]) - (s["work_tau"] - s["work_damp"] + s["work_contact"])
    return abs(res), abs(s["work_tau"]) + abs(s["work_damp"]) + abs(s["work_contact"])


def test_energy_ledger_closes_at_first_order():
    """The residual halves with the step (first order) and is small against the energy that flowed
    (under 0.2 % of it at h = 2.5e-4 s; the free model's test bounds it by 0.1 %, but this drop's
    first-order term is about twice as large, its halving as clean)."""
    r = [_ledger_residual(h) for h in (1e-3, 5e-4, 2.5e-4)]
    res = [x[0] for x in r]
    assert res[2] < 2e-3 * r[2][1]
    assert 1.6 < res[0] / res[1] < 2.5 and 1.6 < res[1] / res[2] < 2.5, res


def _floating_tilt(q):
    """The floating sole's side-to-side tilt: asin of the world z component of the floating foot's
    y axis, from the model's link poses (the foot is q7r's child)."""
    R = walk.ext_model(ROOT).link_poses(q)[T.idx["q7r"], :3, :3]
    return float(np.arcsin(R[2, 1]))


def test_the_level_foot_torque_is_the_floating_soles_tilt_fed_back_to_its_ankle_roll():
    """k_level, d_level add -(k_level phi + d_level q7r') to the floating ankle roll's held torque
    at the period's start state (phi the floating sole's tilt, from the link poses), and nothing
    else; on the models without ankle rolls they change nothing."""
    q = walk.initial_posture(root=ROOT)
    qd = np.zeros(NV)
    q[T.idx["q7r"]], qd[T.idx["q7r"]] = 0.1, 0.2
    phi = _floating_tilt(q)
    assert abs(phi) > 0.01
    taus = {}
    for k, d in ((0.0, 0.0), (400.0, 30.0)):
        w = walk.Walker(root=ROOT, k_level=k, d_level=d)
        w.reset(q, qd)
        w.step()
        taus[k] = w.state()["tau"]
    diff = taus[400.0] - taus[0.0]
    j = T.idx["q7r"]
    assert diff[j] == pytest.approx(-(400.0 * phi + 30.0 * 0.2), rel=1e-9)
    assert np.all(np.delete(diff, j) == 0.0)
    for root in ("4dof", "6dof"):
        t = {}
        for k in (0.0, 400.0):
            w = walk.Walker(root=root, k_level=k, d_level=k)
            w.reset(walk.initial_posture(root=root))
            w.step()
            t[k] = w.state()["tau"]
        assert np.array_equal(t[0.0], t[400.0]), root


def test_the_level_foot_source_alone_books_all_the_work():
    """Only the levelling on (no task gains, no feed-forward, no springs), one time step a control
    period, the floating foot tilted and moving: work_tau is level_foot's alone, the other sources
    book nothing, and its work from the recorded states, h tau (v + v+) / 2 summed, agrees."""
    off = {"kp": [0.0, 0.0, 0.0], "amp_f5": 0.0, "amp_w11": 0.0, "amp_f6": 0.0, "amp_f7": 0.0, "k_ankle": 0.0,
           "k_trunk": 0.0}
    w = walk.Walker(root=ROOT, **dict(off, k_level=200.0, d_level=5.0, substeps=1))
    q = walk.initial_posture(root=ROOT)
    q[T.idx["q7r"]] = 0.2
    w.reset(q)
    j = T.idx["q7r"]
    h = w.params.dt_control
    oracle, prev = 0.0, w.state()
    for _ in range(60):
        w.step()
        s = w.state()
        assert s["steps"] == prev["steps"]
        oracle += h * s["tau"][j] * 0.5 * (prev["qd"][j] + s["qd"][j])
        prev = s
    net = s["work_source"]
    assert abs(s["work_tau"]) > 1e-3
    assert abs(net["level_foot"] - s["work_tau"]) <= 1e-12 * abs(s["work_tau"])
    assert abs(net["level_foot"] - oracle) <= 1e-9 * abs(oracle)
    assert all(net[k] == 0.0 for k in walk.SOURCES if k not in ("level_foot", "task"))
    assert abs(net["task"]) <= 1e-12 * abs(s["work_tau"])

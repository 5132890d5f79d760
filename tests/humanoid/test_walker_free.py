"""The 6-coordinate walker model (humanoid_r_free): swap relabelling, sole corners, free roll, invariants."""
from __future__ import annotations

import numpy as np
import pytest

walk = pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait  # noqa: E402
from codegen import humanoid_model as H  # noqa: E402

ROOT = "6dof"
T = walk.table(ROOT)
NV = T.nv


def random_state(rng, scale_q=0.4, scale_qd=1.0):
    """A random state of the free model: the root anywhere near its start, rolled and yawed too."""
    q = walk.initial_posture(root=ROOT)
    q[T.root[:3]] += 0.1 * rng.standard_normal(3)
    q += scale_q * rng.uniform(-1, 1, NV) * (np.arange(NV) >= 3)
    qd = scale_qd * rng.standard_normal(NV)
    return q, qd


def test_the_table_is_the_free_model():
    """Six root coordinates (x, y, z, yaw, pitch, roll), none locked; ten contacts: each sole's
    four corners and its toe tip, every corner's partner the same corner of the other foot."""
    assert T.model_name == "humanoid_r_free" and NV == 24
    assert [T.names[i] for i in T.root] == ["tx", "ty", "tz", "rz", "ry", "rx"]
    assert len(T.contacts) == 10
    for c, name in enumerate(T.contacts):
        other = [k for k in range(10) if T.contact_foot[k] != T.contact_foot[c] and
                 T.contact_part[k] == T.contact_part[c] and T.contact_edge[k] == T.contact_edge[c]]
        assert len(other) == 1 and T.contacts[other[0]] == H.swap_name(name)
    # the locked model keeps its six centre-line points
    assert walk.table("4dof").contacts == ["heel_s", "ball_s", "toe_s", "heel_f", "ball_f", "toe_f"]


def test_swap_moves_no_point_and_keeps_the_energy():
    """At random states with the root rolled and yawed and every coordinate moving, the swap map
    moves no named point (corners included), changes no velocity and no energy, to 1e-9, by the
    model's kernels; swapping back is the identity."""
    rng = np.random.default_rng(11)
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


def test_the_old_level_snap_is_caught_on_the_free_model():
    """The swap_snap fault (the new root levelled, its angles zeroed) jumps the points: caught."""
    r = gait.run(steps=2, max_time=4, progress=False, drmsi_every=0, fault="swap_snap", root=ROOT)
    inv = r["summary"]["invariants"]
    assert r["summary"]["steps"] >= 1
    assert not inv["swap_position_jump_m"]["ok"] and inv["swap_position_jump_m"]["value"] > 1e-4


KP_HOLD = 3000.0  # the test's joint stiffness [N m/rad]: a stiff hold of the posture, not a controller


def _hold(q, duration=0.15, h=1e-3, roll_moment=0.0):
    """The free model from rest at q, every actuated joint held stiff at its start angle (its
    gravity torque plus KP_HOLD times the error, updated every step; damping is the joints' own),
    the root and the passive toe joints free, ``roll_moment`` [N m] applied on the root's roll rx:
    the state after ``duration``."""
    m = walk.ext_model(ROOT)
    act = np.array([bool(T.c.actuated[i]) for i in range(NV)])
    w = walk.Walker(root=ROOT)
    w.reset(q)
    x, rx = q.copy(), []
    for _ in range(int(round(duration / h))):
        tau = np.where(act, m.gravity(x) + KP_HOLD * (q - x), 0.0)
        tau[T.idx["rx"]] = roll_moment
        w.integrate(tau, h, 1)
        x = w.state()["q"]
        rx.append(x[T.idx["rx"]])
    s = w.state()
    s["rx_path"] = np.array(rx)
    return s


def test_one_foot_under_a_centred_body_rolls_over_its_inner_edge():
    """On the right foot alone with the centre of mass over the mid-sagittal plane (the start
    posture: 0.135 m inside the sole's centre line, beyond its 0.045 m half width) the free root
    rolls toward the body (a negative roll about +x), onto the inner corners, the outer ones off
    the floor; no corner goes below it. The locked model has no roll coordinate to do this."""
    q = walk.initial_posture(root=ROOT)
    s = _hold(q, duration=0.4)
    rx = s["q"][T.idx["rx"]]
    assert rx < -0.01, rx
    assert s["min_foot_z"] > -1e-3
    P = dict(zip(T.points, walk.ext_model(ROOT).point_positions(s["q"])))
    assert P["heel_out_s"][2] > 1e-3 and P["ball_out_s"][2] > 1e-3
    assert abs(P["heel_in_s"][2]) < 1e-3 and abs(P["ball_in_s"][2]) < 1e-3
    assert "rx" not in walk.table("4dof").names


def test_both_feet_flat_hold_a_centred_body():
    """With both feet flat (a symmetric crouch) the same body stands: the corners of the two soles
    supply the moment; the root's roll stays within the stiff hold's give (its torque error over
    KP_HOLD, a few mrad) and does not grow, where on one foot it runs away (above)."""
    s = _hold(H.crouch(0.2, variant="free"))
    path = s["rx_path"]
    assert np.max(np.abs(path)) < 0.01 and abs(s["q"][T.idx["rz"]]) < 1e-3, s["q"][T.root]
    assert abs(path[-1]) < 2 * np.max(np.abs(path[: len(path) // 2]))  # bounded, not tipping
    assert s["min_foot_z"] > -1e-3


@pytest.mark.slow
def test_an_applied_roll_moment_beyond_the_soles_capacity_rolls_the_root():
    """Both feet flat, a roll moment on the root beyond what the two soles can supply about
    their outer edges tips the body; one well inside it does not. The capacity is the weight times
    the distance from the centre of mass to the edge (0.135 + 0.045 m)."""
    q = H.crouch(0.2, variant="free")
    cap = walk.ext_model(ROOT).total_mass * 9.81 * (H.HIP_HALF + H.FOOT_WIDTH / 2)
    out = {k: _hold(q, duration=0.3, roll_moment=k * cap)["q"][T.idx["rx"]] for k in (0.5, 1.5)}
    assert abs(out[0.5]) < 1e-3, out
    assert out[1.5] > 0.02, out


def test_a_short_walk_meets_every_invariant():
    """The paper's controller on the free model, to its fall or 3 steps: every invariant of the
    run (floor, corners included; swap continuity; impulses; stops; friction) met, the energy
    ledger closing to first order against its flows."""
    r = gait.run(steps=3, max_time=6, progress=False, drmsi_every=0, root=ROOT)
    s = r["summary"]
    inv = s["invariants"]
    assert inv["all_ok"], {k: v for k, v in inv.items() if isinstance(v, dict) and not v["ok"]}
    assert abs(inv["ledger_residual_J"]["value"]) < 0.05 * inv["ledger_flows_J"]["value"]
    assert s["root"] == ROOT and s["model"] == "humanoid_r_free"


def _ledger_residual(h, T_end=0.3, seed=2):
    """|E(T) - E(0) - (W_tau - W_damp + W_contact)| and the flows for a drop of the free model onto
    the floor with random rates and a fixed random torque, in steps of h; the energy checked
    against the model's kernels."""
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
    """The free model's ledger: the residual halves with the step (first order) and is small
    against the energy that flowed; no impulse pulls or adds energy, no corner sinks."""
    r = [_ledger_residual(h) for h in (1e-3, 5e-4, 2.5e-4)]
    res = [x[0] for x in r]
    assert res[2] < 1e-3 * r[2][1]
    assert 1.6 < res[0] / res[1] < 2.5 and 1.6 < res[1] / res[2] < 2.5, res


def test_the_balance_torque_is_the_roll_feedback_on_the_waist_roll():
    """k_roll, d_roll add -(k_roll rx + d_roll rx') to the waist roll's held torque at the period's
    start state, and nothing else; on the locked model (no roll coordinate) they change nothing."""
    q = walk.initial_posture(root=ROOT)
    qd = np.zeros(NV)
    q[T.idx["rx"]], qd[T.idx["rx"]] = -0.02, -0.1
    taus = {}
    for k, d in ((0.0, 0.0), (400.0, 30.0)):
        w = walk.Walker(root=ROOT, k_roll=k, d_roll=d)
        w.reset(q, qd)
        w.step()
        taus[k] = w.state()["tau"]
    diff = taus[400.0] - taus[0.0]
    w11 = T.idx["q11"]
    assert diff[w11] == pytest.approx(-(400.0 * -0.02 + 30.0 * -0.1), rel=1e-12)
    assert np.all(np.delete(diff, w11) == 0.0)
    t4 = {}
    for k in (0.0, 400.0):
        w = walk.Walker(k_roll=k, d_roll=k)
        w.reset(walk.initial_posture())
        w.step()
        t4[k] = w.state()["tau"]
    assert np.array_equal(t4[0.0], t4[400.0])

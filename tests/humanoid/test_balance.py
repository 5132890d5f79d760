"""bindings/humanoid/balance.py: the roll and yaw moments the walker's locked root coordinates
supply, recomputed with Pinocchio's RNEA on the same URDF, read off real walker steps (the walker's
own equation of motion closes on its free rows with them), and the sole's capacity."""
from __future__ import annotations

import numpy as np
import pytest

from bindings.humanoid import balance as B
from bindings.humanoid import walker as W

pin = pytest.importorskip("pinocchio")


@pytest.fixture(scope="module")
def steps():
    """300 control periods of the default walk: each one's last time step, as balance reads it."""
    w = W.Walker()
    w.reset(W.initial_posture())
    rows = []
    for _ in range(300):
        w.step()
        s = w.state()
        swapped = any(e[0] == "swap" for e in s["events"])
        rows.append((s["q_step"], s["qd_step"], s["qd_pre_swap"] if swapped else s["qd"], s["force"],
                     s["stop_torque"], s["tau"]))
    h = w.params.dt_control / w.params.substeps
    return [np.array([r[i] for r in rows]) for i in range(6)] + [h, W.params_dict(w.params)]


def test_the_steps_are_read_right(steps):
    """With the recorded start state, end rates, forces and torques, the walker's equation of
    motion on its 22 free coordinates closes (it fails if any of them is the wrong one)."""
    q, qd, qde, F, st, tau, h, p = steps
    res = B.residual_free(q, qd, qde, F, st, tau, h, p)
    assert np.median(res) < 1e-8 and np.max(res) < 1e-2, (np.median(res), np.max(res))
    wrong = B.residual_free(q, qd, qde, 0 * F, st, tau, h, p)
    assert np.median(wrong) > 1.0


def test_locked_moments_match_pinocchio_rnea(steps):
    """The same moments from Pinocchio's RNEA (its own model of the locked URDF) on the same states:
    tau_rnea on rz and rx minus the contact forces' moment."""
    q, qd, qde, F, st, tau, h, p = steps
    ours = B.locked_moments(q, qd, qde, F, h)
    model = pin.buildModelFromUrdf(str(B.locked_urdf_path()))
    data = model.createData()
    names = list(model.names)[1:]
    assert sorted(names) == sorted(W.NAMES + list(B.LOCKED))
    idx = {n: model.joints[model.getJointId(n)].idx_v for n in names}
    cm = B.contact_moment(q, F)
    for k in range(0, len(q), 7):
        x, v, a = np.zeros(model.nv), np.zeros(model.nv), np.zeros(model.nv)
        for i, n in enumerate(W.NAMES):
            x[idx[n]], v[idx[n]], a[idx[n]] = q[k, i], qd[k, i], (qde[k, i] - qd[k, i]) / h
        t = pin.rnea(model, data, x, v, a)
        ref = np.array([t[idx["rx"]] - cm[k, 0], t[idx["rz"]] - cm[k, 2]])
        np.testing.assert_allclose(ours[k], ref, rtol=1e-9, atol=1e-7 * (1 + np.max(np.abs(ref))))
    assert np.max(np.abs(ours[:, 0])) > 10.0  # a walk needs a roll moment: the comparison is not of zeros


def test_the_free_pitch_row_of_the_locked_model_is_the_walkers():
    """Inserting rz, rx at zero changes nothing else: the locked model's mass matrix on the
    walker's coordinates is the walker model's (the same robot)."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.5, 0.5, (3, W.NV))
    m = B.locked_model()
    keep = [list(m.joint_names).index(n) for n in W.NAMES]
    Ml = m.mass_matrix(B._to_locked(m, q))[:, keep][:, :, keep]
    np.testing.assert_allclose(Ml, W.ext_model().mass_matrix(q), rtol=1e-10, atol=1e-12)


def test_capacity():
    """A sole 0.09 m wide at 600 N: 27 N m of roll; the twisting bound mu N rho with rho the mean
    distance over a 0.22 x 0.09 rectangle (a square's is 0.3826 of its side)."""
    F = np.zeros((1, len(W.CONTACTS), 3))
    F[0, 0, 2], F[0, 1, 2] = 400.0, 200.0
    cap = B.capacity(F, 0.7)
    assert cap[0, 0] == pytest.approx(600 * 0.045)
    assert B.mean_twist_radius(1.0, 1.0) == pytest.approx(0.38260, abs=1e-4)
    assert cap[0, 1] == pytest.approx(0.7 * 600 * B.mean_twist_radius())
    out = B.per_step(np.array([0.1, 0.2, 0.3]), np.array([[30.0, 1.0], [10.0, 2.0], [5.0, 40.0]]),
                     np.array([[27.0, 27.0]] * 3), np.array([0.25]))
    assert [s["step"] for s in out["steps"]] == [0, 1]
    assert out["steps"][0]["roll_max_Nm"] == 30.0 and out["steps"][0]["roll_over_fraction"] == 0.5
    assert out["steps"][1]["yaw_over_fraction"] == 1.0


def test_spring_torque_is_the_energys_gradient():
    """spring_torque = -grad walker.spring_energy (central differences, exact for a quadratic)."""
    p = W.default_params()
    q = np.random.default_rng(4).uniform(-1, 1, W.NV)
    g = np.array([-(W.spring_energy(q + 0.5 * e, p) - W.spring_energy(q - 0.5 * e, p)) for e in np.eye(W.NV)])
    np.testing.assert_allclose(B.spring_torque(q, p)[0], g, atol=1e-9)
    assert np.count_nonzero(g) == 3


def test_a_walk_reports_its_locked_moments():
    """gait.run books the locked moments of every recorded period: per step and over the run, the
    free rows closing (the inputs were the step's), and the step inputs not kept in the trajectory."""
    from bindings.humanoid import gait

    r = gait.run(steps=3, progress=False, drmsi_every=0)
    rep, tr = r["summary"]["locked_moments"], r["trajectory"]
    assert tr["lock_moment"].shape == tr["lock_capacity"].shape == (len(tr["t"]), 2)
    assert rep["free_row_residual_median"] < 1e-8 and rep["free_row_residual_max"] < 1e-2
    assert [s["step"] for s in rep["steps"]] == [0, 1, 2, 3][:len(rep["steps"])]
    assert rep["stats"]["roll"]["max_Nm"] == pytest.approx(np.max(np.abs(tr["lock_moment"][:, 0])))
    assert not any(k in tr for k in ("q_step", "qd_step", "qd_step_end", "side_step"))


def test_the_locked_model_is_the_generated_one_with_two_joints_more():
    """The balance model is built from the description's export, which is generated/'s URDF byte
    for byte (an installed wheel has no generated/ folder to read it from), plus rz and rx."""
    from pathlib import Path

    from codegen.models import MODELS
    from codegen.urdf import to_urdf

    shipped = Path(__file__).resolve().parents[2] / "generated" / B.MODEL / f"{B.MODEL}.urdf"
    assert to_urdf(MODELS[B.MODEL]()) == shipped.read_text()
    text = B.locked_urdf_text()
    assert text.count("<joint ") == shipped.read_text().count("<joint ") + 2
    assert B.locked_model().nv == W.NV + 2

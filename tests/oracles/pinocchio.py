"""Pinocchio as the oracle of a Model's kernels: M, h, g, the points' positions, their Jacobians
(LOCAL_WORLD_ALIGNED), J'q' and the COM, against ``buildModelFromUrdf`` on a URDF file."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def robots_dir() -> Path | None:
    """example-robot-data's robots/ folder, or None when the package is missing."""
    import sysconfig

    for key in ("purelib", "platlib"):
        d = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    return None


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise AssertionError(f"shapes differ: {a.shape} vs {b.shape}")
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0))


def compare(model, urdf, mimic: bool, rng, trials: int = 3) -> dict[str, float]:
    """Largest relative errors of ``model`` (bindings.Model loaded from ``urdf``'s folder) against
    Pinocchio on ``urdf``: keys M, h, g, P, J, Jdqd, com. Raises AssertionError if the joint
    order differs from Pinocchio's.

    ``mimic`` is how Pinocchio reads the file: True, ``buildModelFromUrdf(path, mimic=True)``, the
    oracle of coupled mimic joints (same coordinates as ours); False, Pinocchio's default, where a
    mimic joint is a coordinate of its own. A model with coupled mimic joints compared with
    ``mimic=False`` is compared through the couplings the manifest states: Pinocchio's tree at
    q_tree = T q + c, v_tree = T qd, and M = T' M_tree T, h = T' h_tree, g = T' g_tree, J = J_tree T
    (J'q' and the COM unprojected). That is the oracle where Pinocchio 4.1's ``mimic=True``
    refuses a file (``talos_full_v2``: a finger mimics a sibling joint that comes later in its
    depth-first order)."""
    import pinocchio as pin

    pm = pin.buildModelFromUrdf(str(urdf), mimic=mimic)
    notes = model.manifest["notes"]["urdf"]
    orig_joint = {v: k for k, v in notes["names"]["joints"].items()}
    orig_link = {v: k for k, v in notes["names"]["links"].items()}
    ours = {orig_joint[n]: i for i, n in enumerate(model.joint_names)}
    couplings = {orig_joint[c["joint"]]: (orig_joint[c["source"]], c["multiplier"], c["offset"])
                 for c in model.manifest.get("mimic", [])}
    # Pinocchio's coordinates, each an affine function of ours: row iv of T and c
    T = np.zeros((pm.nv, model.nv))
    c = np.zeros(pm.nv)
    order = []
    for j in range(1, pm.njoints):
        jm = pm.joints[j]
        if jm.nv == 0:  # a mimic joint (mimic=True): no coordinate of its own
            continue
        name = pm.names[j]
        if name in ours:
            T[jm.idx_v, ours[name]] = 1.0
            order.append(name)
        elif name in couplings:
            src, mult, off = couplings[name]
            T[jm.idx_v, ours[src]], c[jm.idx_v] = mult, off
        else:
            raise AssertionError(f"Pinocchio's joint {name!r} is neither a coordinate nor a coupled mimic joint")
    if order != [orig_joint[n] for n in model.joint_names]:
        raise AssertionError(f"joint order differs from Pinocchio's: {[orig_joint[n] for n in model.joint_names]} "
                             f"vs {order}")
    frames = []
    for p in model.points:
        name = orig_link.get(p, p)
        # a link's frame is a BODY frame (a joint may share its name: ANYmal C's LF_HFE)
        if not pm.existFrame(name, pin.BODY):
            raise AssertionError(f"Pinocchio has no body frame {name!r}")
        frames.append(pm.getFrameId(name, pin.BODY))
    # our armature is on our coordinates: Pinocchio's where the coordinates are the same, else
    # added after the projection
    armature = model.manifest.get("armature", 0.0)
    arm = 0.0
    if pm.nv == model.nv:
        pm.armature = np.full(pm.nv, armature)
    else:
        arm = armature * np.eye(model.nv)
    return errors(model, pm, frames, T, c, arm, rng, trials)


def errors(model, pm, frames, T, c, arm, rng, trials: int, m_from_rnea: bool = False) -> dict[str, float]:
    """The largest relative errors of ``model``'s kernels against Pinocchio's model ``pm`` at
    ``trials`` random (q, qd) in [-1, 1]: Pinocchio's coordinates (in its v order) are
    T q + c and its velocities T qd; M = T' M_pin T + arm, h = T' h_pin, g = T' g_pin,
    J = J_pin T; J'q', the positions and the COM unprojected. ``frames``: Pinocchio's frame of each
    of the model's points, in order; a continuous joint's angle maps to (cos, sin). With
    ``m_from_rnea`` M is taken from RNEA's columns (Pinocchio 4.1's crba is wrong below a mimic
    joint that has children). Keys M, h, g, P, J, Jdqd, com. Both oracles use it: ``compare`` and
    oracles.reroot.compare_exported."""
    import pinocchio as pin

    joints = [(pm.joints[j].idx_q, pm.joints[j].nq, pm.joints[j].idx_v)
              for j in range(1, pm.njoints) if pm.joints[j].nv > 0]
    from bindings import InertiaError

    pd = pm.createData()
    singular = getattr(model, "singular_mass_matrix", None)  # a Model; the tests' kernel wrappers have none
    err = {k: 0.0 for k in ("M", "h", "g", "P", "J", "Jdqd", "com")}
    for _ in range(trials):
        q = rng.uniform(-1.0, 1.0, model.nv)
        qd = rng.uniform(-1.0, 1.0, model.nv)
        qt, vt = T @ q + c, T @ qd
        qp = np.zeros(pm.nq)
        for iq, nq, iv in joints:
            if nq == 2:  # continuous: (cos, sin)
                qp[iq], qp[iq + 1] = np.cos(qt[iv]), np.sin(qt[iv])
            else:
                qp[iq] = qt[iv]
        gp = pin.computeGeneralizedGravity(pm, pd, qp)
        if m_from_rnea:
            Mp = np.column_stack([pin.rnea(pm, pd, qp, np.zeros(pm.nv), e) - gp for e in np.eye(pm.nv)])
        else:
            Mp = pin.crba(pm, pd, qp)
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
        hp = pin.rnea(pm, pd, qp, vt, np.zeros(pm.nv)) - gp
        if singular:  # M is refused, as it must be: Pinocchio's is as singular
            assert np.linalg.matrix_rank(T.T @ Mp @ T + arm) < model.nv, "a refused M that Pinocchio finds definite"
            for call in (lambda: model.mass_matrix(q), lambda: model.bias(q, qd), lambda: model.gravity(q)):
                try:
                    call()
                except InertiaError:
                    continue
                raise AssertionError(f"{model.name}: M is singular but a dynamics kernel was not refused")
        else:
            err["M"] = max(err["M"], rel(model.mass_matrix(q), T.T @ Mp @ T + arm))
            err["h"] = max(err["h"], rel(model.bias(q, qd), T.T @ hp))
            err["g"] = max(err["g"], rel(model.gravity(q), T.T @ gp))
        pin.forwardKinematics(pm, pd, qp, vt, np.zeros(pm.nv))
        pin.updateFramePlacements(pm, pd)
        P = model.point_positions(q)
        Js = model.jacobians(q) if len(frames) else []
        for i, fid in enumerate(frames):
            err["P"] = max(err["P"], rel(P[i], pd.oMf[fid].translation))
            a = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
            err["Jdqd"] = max(err["Jdqd"], rel(model.jacobian_dot_qdot(q, qd, i), np.r_[a.linear, a.angular]))
        for i, fid in enumerate(frames):
            Jp = pin.computeFrameJacobian(pm, pd, qp, fid, pin.LOCAL_WORLD_ALIGNED) @ T
            err["J"] = max(err["J"], rel(model.jacobian(q, i), Jp), rel(Js[i], Jp))
        if getattr(model, "total_mass", 1.0) > 0:
            err["com"] = max(err["com"], rel(model.com(q), pin.centerOfMass(pm, pd, qp)))
    return err

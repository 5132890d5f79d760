"""The oracles of a re-rooted URDF model (``python -m codegen --urdf FILE --root LINK``,
docs/urdf.md, "Re-rooting"), used by tests/codegen/test_urdf_read_reroot.py and ``python -m oracles.corpus
--rooted FILE=LINK``:

- ``compare_exported``: the kernels against Pinocchio on the model's own exported URDF
  (``DIR/<m>.urdf``, the re-rooted tree with its fixed joints fused): M, h, g, every point's
  position, J (LOCAL_WORLD_ALIGNED) and J'q', the COM; each point is a frame added to Pinocchio's
  model at the point's body and offset (the exported file has only the bodies);
- ``relative_pose_errors``: every pair of links has the same relative pose in the original URDF
  (Pinocchio on the original file) and in the re-rooted model (Pinocchio on the exported file,
  each link's original frame placed in its body by ``notes.urdf.root.link_frames``) at
  corresponding q, q = sign * q_urdf[index] by ``notes.urdf.root.q_map``.

Errors are max |a - b| / max(max |b|, 1) (the corpus' measure); the relative poses are compared as
4 x 4 homogeneous matrices (rotation entries and translations [m]).
"""
from __future__ import annotations

import numpy as np

from .pinocchio import errors, rel as _rel


def _pin_q(pm, q_by_name: dict[str, float]):
    """Pinocchio's configuration for joint values given by joint name (continuous: cos, sin)."""
    qp = np.zeros(pm.nq)
    for j in range(1, pm.njoints):
        jm = pm.joints[j]
        if jm.nv == 0:  # a mimic joint (mimic=True): Pinocchio fills it
            continue
        x = q_by_name[pm.names[j]]
        if jm.nq == 2:
            qp[jm.idx_q], qp[jm.idx_q + 1] = np.cos(x), np.sin(x)
        else:
            qp[jm.idx_q] = x
    return qp


def _coords(pm) -> list[str]:
    """Pinocchio's coordinate joints in the order of v."""
    out = [(pm.joints[j].idx_v, pm.names[j]) for j in range(1, pm.njoints) if pm.joints[j].nv > 0]
    return [n for _, n in sorted(out)]


def compare_exported(model, exported, mimic: bool, rng, trials: int = 3) -> dict[str, float]:
    """Largest relative errors of ``model`` (a bindings.Model, or anything with its kernel methods
    and ``manifest``) against Pinocchio on ``exported`` (the model's own URDF): keys M, h, g, P, J,
    Jdqd, com. Raises AssertionError if the joint order differs from Pinocchio's on that file."""
    import pinocchio as pin

    man = model.manifest
    names = list(model.joint_names)
    T = None
    try:
        pm = pin.buildModelFromUrdf(str(exported), mimic=mimic)
    except ValueError:
        # Pinocchio's mimic=True needs a mimic joint's source earlier in its walk; re-rooting can
        # put a mimic joint first: then the tree (mimic=False), projected as the kernels are
        if not (mimic and man.get("mimic")):
            raise
        pm = pin.buildModelFromUrdf(str(exported), mimic=False)
        T = tree_coupling(man)
        names = [j["name"] for j in man["tree_joints"]]
    if _coords(pm) != names:
        raise AssertionError(f"joint order differs from Pinocchio's on {exported}: {names} vs {_coords(pm)}")
    projected = T is not None
    if T is None:
        T = (np.eye(model.nv), np.zeros(model.nv))
    pin_mimic = any(pm.joints[j].nv == 0 for j in range(1, pm.njoints))
    frames = []
    for p in model.manifest["points"]:
        body = pm.getFrameId(p["link"], pin.BODY)
        if body >= len(pm.frames):
            raise AssertionError(f"Pinocchio has no body frame {p['link']!r} in {exported}")
        fb = pm.frames[body]
        place = fb.placement * pin.SE3(np.eye(3), np.asarray(p["offset"], dtype=float))
        frames.append(pm.addFrame(pin.Frame("point_" + p["name"], fb.parentJoint, body, place, pin.OP_FRAME)))
    # the model's armature is on its coordinates: Pinocchio's where the coordinates are the same,
    # else added after the projection (T' (M + a I) T would add it to each mimic source again)
    armature = model.manifest.get("armature", 0.0)
    arm = 0.0
    if not projected:
        pm.armature = np.full(pm.nv, armature)
    else:
        arm = armature * np.eye(model.nv)
    # M from RNEA's columns where Pinocchio has mimic joints: its 4.1 crba is wrong below one
    return errors(model, pm, frames, T[0], T[1], arm, rng, trials, m_from_rnea=pin_mimic)


def tree_coupling(manifest: dict) -> tuple[np.ndarray, np.ndarray]:
    """(T, c) of a coupled model's manifest: the tree's joints (``tree_joints`` order) are T q + c."""
    coords = [j["name"] for j in manifest["joints"]]
    mm = {m["joint"]: m for m in manifest.get("mimic", [])}
    tree = [j["name"] for j in manifest["tree_joints"]]
    T, c = np.zeros((len(tree), len(coords))), np.zeros(len(tree))
    for r, n in enumerate(tree):
        if n in mm:
            T[r, coords.index(mm[n]["source"])] = mm[n]["multiplier"]
            c[r] = mm[n]["offset"]
        else:
            T[r, coords.index(n)] = 1.0
    return T, c


def _homogeneous(R, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def relative_pose_errors(manifest: dict, original, exported, mimic: bool, rng, trials: int = 3) -> float:
    """The largest difference between the relative poses X_a^-1 X_b of every pair of links (a, b)
    in the original URDF (Pinocchio on ``original``) and in the re-rooted model described by
    ``manifest`` (Pinocchio on ``exported``, the model's URDF), at random q_urdf and the q the
    manifest's q_map gives for it.

    Both files are loaded as trees (``mimic=False``) and every joint is set by name: the
    coordinates from q, each coupled mimic joint (``mimic``: the manifest has couplings) from
    its source as the manifest states, so the check does not depend on which files Pinocchio's
    ``mimic=True`` accepts (it refuses talos_full_v2, whose fingers mimic a later sibling)."""
    import pinocchio as pin

    notes = manifest["notes"]["urdf"]
    rr = notes["root"]
    names = notes["names"]["links"]  # original link name -> identifier
    ident = {v: k for k, v in notes["names"]["joints"].items()}  # identifier -> original name
    couplings = manifest.get("mimic", []) if mimic else []
    po = pin.buildModelFromUrdf(str(original), mimic=False)
    pe = pin.buildModelFromUrdf(str(exported), mimic=False)
    do, de = po.createData(), pe.createData()
    followers = {ident[m["joint"]] for m in couplings}
    # q_urdf: the model generated from the file without --root: Pinocchio's order, mimic joints out
    orig = [n for n in _coords(po) if n not in followers]
    if len(rr["q_map"]) != len(orig):
        raise AssertionError(f"q_map has {len(rr['q_map'])} entries, the original model {len(orig)} coordinates")

    def with_mimic(values: dict, name) -> dict:
        for m in couplings:
            values[name(m["joint"])] = m["multiplier"] * values[name(m["source"])] + m["offset"]
        return values

    worst = 0.0
    for _ in range(trials):
        qo = rng.uniform(-1.0, 1.0, len(orig))
        qn = {m["joint"]: m["sign"] * qo[m["index"]] for m in rr["q_map"]}
        if sorted(ident[j] for j in qn) != sorted(orig):
            raise AssertionError("q_map does not cover the original model's coordinates")
        pin.framesForwardKinematics(po, do, _pin_q(po, with_mimic(dict(zip(orig, qo)), lambda n: ident[n])))
        qn = with_mimic(qn, lambda n: n)
        pin.framesForwardKinematics(pe, de, _pin_q(pe, qn))
        Xo, Xn = [], []
        for ln, lid in names.items():
            Xo.append(do.oMf[po.getFrameId(ln, pin.BODY)].homogeneous)
            if lid in rr["link_frames"]:
                body = notes["bodies"][lid]
                f = rr["link_frames"][lid]
                Xb = de.oMf[pe.getFrameId(body, pin.BODY)].homogeneous
                Xn.append(Xb @ _homogeneous(np.asarray(f["R"]), f["xyz"]))
            else:  # welded to the new root: the world frames, the exported file's root "world"
                f = notes["world_frames"][lid]
                Xn.append(_homogeneous(np.asarray(f["R"]), f["xyz"]))
        for a in range(len(Xo)):
            ia, ib = np.linalg.inv(Xo[a]), np.linalg.inv(Xn[a])
            for b in range(len(Xo)):
                worst = max(worst, _rel(ib @ Xn[b], ia @ Xo[b]))
    return worst

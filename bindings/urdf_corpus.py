"""The URDF corpus oracle: generated kernels against Pinocchio on the original URDF files.

``python -m bindings.urdf_corpus --out docs/robots.md [--opt -O1] [--only SUBSTRING]
[--rooted FILE=LINK ...]``: for every
URDF of example-robot-data that Pinocchio loads, ``python -m codegen --urdf FILE --out TMP``,
``Model.load(TMP)``, and the largest relative error (max |a - b| / max(max |b|, 1)) of M, h, g,
the points' positions, J (LOCAL_WORLD_ALIGNED), J'q' and the COM at random q, written as a
markdown table with the refusal message of the files the reader refuses.

Conventions of the comparison: Pinocchio's fixed-base model (``buildModelFromUrdf(path,
mimic=...)``); a continuous joint's angle q maps to Pinocchio's (cos q, sin q); coupled mimic joints
compare with ``mimic=True``, independent ones with ``mimic=False``; every point is the origin of a
link frame, compared with Pinocchio's frame of the same original name.

A ``--rooted FILE=LINK`` row is FILE re-rooted at LINK (``python -m codegen --root LINK``): its
kernels are compared with Pinocchio on the exported URDF, and its links' relative poses with
Pinocchio on the original file (bindings/urdf_reroot.py); the note gives the pose error.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ._cli import Parser

ROOT = Path(__file__).resolve().parent.parent


def robots_dir() -> Path | None:
    """example-robot-data's robots/ folder, or None when the package is missing."""
    import sysconfig

    for key in ("purelib", "platlib"):
        d = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    return None


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise AssertionError(f"shapes differ: {a.shape} vs {b.shape}")
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0))


def compare(model, urdf, mimic: bool, rng, trials: int = 3) -> dict[str, float]:
    """Largest relative errors of ``model`` (bindings.Model loaded from ``urdf``'s folder) against
    Pinocchio on ``urdf``: keys M, h, g, P, J, Jdqd, com. Raises AssertionError if the joint
    order differs from Pinocchio's."""
    import pinocchio as pin

    pm = pin.buildModelFromUrdf(str(urdf), mimic=mimic)
    pd = pm.createData()
    notes = model.manifest["notes"]["urdf"]
    orig_joint = {v: k for k, v in notes["names"]["joints"].items()}
    orig_link = {v: k for k, v in notes["names"]["links"].items()}
    coords = []
    for j in range(1, pm.njoints):
        jm = pm.joints[j]
        if jm.nv == 0:  # a mimic joint (mimic=True): no coordinate of its own
            continue
        coords.append((pm.names[j], jm.idx_q, jm.nq, jm.idx_v))
    ours = [orig_joint[n] for n in model.joint_names]
    if [c[0] for c in coords] != ours or [c[3] for c in coords] != list(range(model.nv)) or pm.nv != model.nv:
        raise AssertionError(f"joint order differs from Pinocchio's: {ours} vs {[c[0] for c in coords]}")
    frames = []
    for p in model.points:
        name = orig_link.get(p, p)
        # a link's frame is a BODY frame (a joint may share its name: ANYmal C's LF_HFE)
        if not pm.existFrame(name, pin.BODY):
            raise AssertionError(f"Pinocchio has no body frame {name!r}")
        frames.append(pm.getFrameId(name, pin.BODY))
    if model.manifest.get("armature"):
        pm.armature = np.full(pm.nv, model.manifest["armature"])
    err = {k: 0.0 for k in ("M", "h", "g", "P", "J", "Jdqd", "com")}
    for _ in range(trials):
        q = rng.uniform(-1.0, 1.0, model.nv)
        qd = rng.uniform(-1.0, 1.0, model.nv)
        qp = np.zeros(pm.nq)
        for _, iq, nq, iv in coords:
            if nq == 2:  # continuous: (cos, sin)
                qp[iq], qp[iq + 1] = np.cos(q[iv]), np.sin(q[iv])
            else:
                qp[iq] = q[iv]
        Mp = pin.crba(pm, pd, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        gp = pin.computeGeneralizedGravity(pm, pd, qp)
        hp = pin.rnea(pm, pd, qp, qd, np.zeros(pm.nv)) - gp
        err["M"] = max(err["M"], _rel(model.mass_matrix(q), Mp))
        err["h"] = max(err["h"], _rel(model.bias(q, qd), hp))
        err["g"] = max(err["g"], _rel(model.gravity(q), gp))
        pin.forwardKinematics(pm, pd, qp, qd, np.zeros(pm.nv))
        pin.updateFramePlacements(pm, pd)
        P = model.point_positions(q)
        Js = model.jacobians(q) if model.points else []
        for i, fid in enumerate(frames):
            err["P"] = max(err["P"], _rel(P[i], pd.oMf[fid].translation))
            a = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
            err["Jdqd"] = max(err["Jdqd"], _rel(model.jacobian_dot_qdot(q, qd, i), np.r_[a.linear, a.angular]))
        for i, fid in enumerate(frames):
            Jp = pin.computeFrameJacobian(pm, pd, qp, fid, pin.LOCAL_WORLD_ALIGNED)
            err["J"] = max(err["J"], _rel(model.jacobian(q, i), Jp), _rel(Js[i], Jp))
        err["com"] = max(err["com"], _rel(model.com(q), pin.centerOfMass(pm, pd, qp)))
    return err


def _row(urdf: Path, base: Path, opt: str, rng, root: str | None = None) -> dict:
    import pinocchio as pin

    from bindings import Model

    rel = str(urdf.relative_to(base))
    name = rel if root is None else f"{rel} (root {root})"
    try:
        pin.buildModelFromUrdf(str(urdf))
    except Exception as exc:  # noqa: BLE001 -- Pinocchio's own refusal is the row's content
        return {"robot": name, "skip": "Pinocchio does not load it: " + str(exc).splitlines()[0].replace(str(urdf), rel)[:160]}
    rel = name
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(urdf), "--out", tmp]
                             + ([] if root is None else ["--root", root]), cwd=ROOT, capture_output=True, text=True)
        t_gen = time.perf_counter() - t0
        if res.returncode != 0:
            msg = [ln for ln in res.stderr.splitlines() if "error" in ln] or res.stderr.splitlines()[-1:]
            msg = msg[0].replace("python -m codegen: error: ", "").replace(str(urdf), rel)
            return {"robot": rel, "refused": msg[:300]}
        cbytes = sum(p.stat().st_size for p in Path(tmp).glob("*.c"))
        t0 = time.perf_counter()
        try:
            model = Model.load(tmp, opt=opt)
        except Exception as exc:  # noqa: BLE001 -- a row of the table, not a crash of the run
            return {"robot": rel, "refused": f"Model.load: {str(exc).splitlines()[0][:200]}"}
        t_cc = time.perf_counter() - t0
        note = {}
        try:
            if root is None:
                err = compare(model, urdf, True, rng)
            else:
                from bindings.urdf_reroot import compare_exported, relative_pose_errors

                exported = Path(tmp) / f"{model.name}.urdf"
                err = compare_exported(model, exported, True, rng)
                pose = relative_pose_errors(model.manifest, urdf, exported, True, rng)
                note = {"note": f"relative link poses vs the original: {pose:.1e}"}
        except Exception as exc:  # noqa: BLE001 -- an order mismatch or a Pinocchio error: a row
            return {"robot": rel, "refused": f"COMPARISON FAILED: {str(exc)[:200]}"}
    return {"robot": rel, "nv": model.nv, "points": len(model.points), "gen": t_gen, "bytes": cbytes,
            "cc": t_cc, "err": err, **note}


def _rooted(spec: str) -> tuple[str, str]:
    """FILE=LINK (FILE relative to example-robot-data's robots/) -> (FILE, LINK)."""
    path, _, link = spec.partition("=")
    if not path or not link:
        raise argparse.ArgumentTypeError(f"expected FILE=LINK, got {spec!r}")
    return path, link


def main(argv=None) -> int:
    ap = Parser(prog="python -m bindings.urdf_corpus", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="markdown file to write")
    ap.add_argument("--opt", default="-O1", help="optimisation flag of the compile (default -O1)")
    ap.add_argument("--only", default="", help="only the URDFs whose path contains this")
    ap.add_argument("--skip", action="append", default=[], metavar="SUBSTRING",
                    help="do not run the URDFs whose path contains this (repeatable): a row says so")
    ap.add_argument("--rows", help="JSON-lines file of finished rows: appended to, and the robots it "
                    "holds are not run again (resumes an interrupted run)")
    ap.add_argument("--rooted", action="append", default=[], type=_rooted, metavar="FILE=LINK",
                    help="also a row of FILE (under example-robot-data's robots/) re-rooted at LINK "
                    "(repeatable; run after the files, whatever --only and --skip say)")
    args = ap.parse_args(argv)
    base = robots_dir()
    if base is None:
        print("example-robot-data is not installed", file=sys.stderr)
        return 2
    for path, _ in args.rooted:
        if not (base / path).is_file():
            ap.error(f"argument --rooted: no file {path!r} under {base}")
    # a private cache: every model compiled afresh, so the compile times are real
    cache = tempfile.mkdtemp(prefix="drm-corpus-")
    os.environ["DRM_KERNELS_CACHE"] = cache
    rng = np.random.default_rng(0)
    rows = []
    files = [(u, None) for u in sorted(base.rglob("*.urdf")) if args.only in str(u.relative_to(base))]
    files += [(base / path, link) for path, link in args.rooted]
    done = {}
    if args.rows and Path(args.rows).exists():
        for line in Path(args.rows).read_text().splitlines():
            r = json.loads(line)
            done[r["robot"]] = r
    try:
        for urdf, root in files:
            rel = str(urdf.relative_to(base)) + ("" if root is None else f" (root {root})")
            if rel in done:
                rows.append(done[rel])
                continue
            if root is None and any(k in rel for k in args.skip):
                rows.append({"robot": rel, "skip": "not run (--skip)"})
                continue
            r = _row(urdf, base, args.opt, rng, root)
            rows.append(r)
            print(r, file=sys.stderr, flush=True)
            if args.rows:
                with open(args.rows, "a") as fh:
                    fh.write(json.dumps(r) + "\n")
            # the table so far, rewritten after every robot: an interrupted run still leaves its rows
            _write(args, rows, len(files))
        _write(args, rows, len(files))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return 0


def _write(args, rows: list, total: int) -> None:
    keys = ("M", "h", "g", "P", "J", "Jdqd", "com")
    out = [
        f"Measured {datetime.date.today().isoformat()} with `python -m bindings.urdf_corpus --out {args.out}"
        f"{' --opt ' + args.opt if args.opt != '-O1' else ''}{' --only ' + args.only if args.only else ''}"
        f"{''.join(' --skip ' + k for k in args.skip)}{' --rows ' + Path(args.rows).name if args.rows else ''}"
        f"{''.join(f' --rooted {p}={k}' for p, k in args.rooted)}`"
        f" (mimic coupled, 3 random q in [-1, 1]^nv; errors max |a - b| / max(max |b|, 1));"
        f" {sum(r.get('skip') != 'not run (--skip)' for r in rows)} of {total} files run.",
        "",
        "| robot | nv | points | codegen s | C bytes | compile s (" + args.opt + ") | max error "
        "(M, h, g, P, J, J'q', COM) | note |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "err" in r:
            worst = max(r["err"].values())
            each = ", ".join(f"{r['err'][k]:.0e}" for k in keys)
            out.append(f"| {r['robot']} | {r['nv']} | {r['points']} | {r['gen']:.1f} | {r['bytes']} | "
                       f"{r['cc']:.1f} | {worst:.1e} ({each}) | {r.get('note', '')}{' |' if 'note' in r else '|'}")
        else:
            out.append(f"| {r['robot']} | | | | | | | {r.get('refused') or r.get('skip')} |")
    Path(args.out).write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())

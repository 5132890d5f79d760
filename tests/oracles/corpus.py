"""The URDF corpus oracle: generated kernels against Pinocchio on the original URDF files.

``PYTHONPATH=tests python -m oracles.corpus --out docs/robots.md [--opt=-O1] [--only SUBSTRING] [--jobs N] [--check]
[--rooted FILE=LINK ...] [--kernels MODE]``: for every
URDF of example-robot-data that Pinocchio loads, ``python -m codegen --urdf FILE --out TMP``,
``Model.load(TMP)``, and the largest relative error (max |a - b| / max(max |b|, 1)) of M, h, g,
the points' positions, J (LOCAL_WORLD_ALIGNED), J'q' and the COM at random q, written as a
markdown table with the refusal message of the files the reader refuses.

Conventions of the comparison: Pinocchio's fixed-base model (``buildModelFromUrdf(path,
mimic=...)``); a continuous joint's angle q maps to Pinocchio's (cos q, sin q); coupled mimic joints
compare with ``mimic=True``, or, where Pinocchio refuses that, with ``mimic=False`` through the
manifest's couplings (``compare``); independent ones with ``mimic=False``; every point is the
origin of a link frame, compared with Pinocchio's frame of the same original name. Each file is one
row with codegen's defaults, plus the rows of ``VARIANTS`` (the same file with other options);
each row's random q are seeded by the row itself, so ``--jobs`` changes nothing but the time.

A row whose options hold ``--root LINK`` (``VARIANTS``: Talos, iCub and Romeo on a sole; or
``--rooted FILE=LINK``) is FILE re-rooted at LINK: its kernels are compared with Pinocchio on the
exported URDF, and its links' relative poses with Pinocchio on the original file
(oracles/reroot.py); the note gives the pose error, which the check bounds too.

``--check`` (what .ci/run uses) exits with status 1 if any row fails: an error above ``TOL``, a
comparison that cannot be made, a compile that fails, or codegen stopping any other way than by a
clear refusal (exit status 2, one line naming the element: an intended refusal, listed as such).
"""
from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np

from bindings.cli.options import Parser

from .pinocchio import compare, robots_dir

ROOT = Path(__file__).resolve().parents[2]


# extra rows: a file read with options other than the defaults (each list is codegen's options)
VARIANTS = {
    # M is singular without an armature (the hands' coordinates move nothing): its M, h and g are
    # refused by default (the row checks the refusal), compared with one
    "romeo_description/urdf/romeo.urdf": [["--armature", "1e-6"]],
    "romeo_description/urdf/romeo_laas_small.urdf": [["--armature", "1e-6"]],
}
# the humanoids also standing on a foot (docs/urdf.md, "Re-rooting")
VARIANTS["romeo_description/urdf/romeo.urdf"].append(["--armature", "1e-6", "--root", "l_sole"])
VARIANTS["icub_description/robots/icub.urdf"] = [["--root", "l_sole"]]
VARIANTS["talos_data/robots/talos_full_v2.urdf"] = [["--root", "left_sole_link"]]
TOL = 1e-9  # the bound on max |a - b| / max(max |b|, 1) every row must meet
# row outcomes: "err" (compared), "refused" (codegen's own clear refusal, exit status 2: intended),
# "skip" (not run, or a file Pinocchio does not load), "failed" (anything else: a defect)


def _seed(key: str) -> int:
    """A row's random q depend on the row alone, not on the order rows run in."""
    return zlib.crc32(key.encode())


def _from_urdf(urdf: Path, opts: list, tmp: str):
    """Model.from_urdf with codegen's options, and its description written as the folder's URDF."""
    from bindings import Model
    from codegen.urdf import write_urdf

    kw, i = {}, 0
    while i < len(opts):
        name, value = opts[i].lstrip("-"), opts[i + 1]
        kw[name] = float(value) if name == "armature" else value
        i += 2
    model = Model.from_urdf(urdf, **kw)
    write_urdf(model.description, Path(tmp) / f"{model.name}.urdf")
    return model


def _row(urdf: Path, base: Path, opts: list, opt: str, from_urdf: bool = False) -> dict:
    import pinocchio as pin

    from bindings import Model

    rel = str(urdf.relative_to(base))
    key = " ".join([rel, *opts])
    try:
        pin.buildModelFromUrdf(str(urdf))
    except Exception as exc:  # noqa: BLE001 -- Pinocchio's own refusal is the row's content
        return {"robot": key, "skip": "Pinocchio does not load it: " + str(exc).splitlines()[0].replace(str(urdf), rel)[:160]}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        if from_urdf:  # no codegen, no compiler: the reader's table and the runtime's loops
            try:
                model = _from_urdf(urdf, opts, tmp)
            except ValueError as exc:  # the reader's refusal: one line naming the element
                return {"robot": key, "refused": str(exc).splitlines()[0].replace(str(urdf), rel)[:300]}
            except Exception as exc:  # noqa: BLE001 -- a row of the table, not a crash of the run
                return {"robot": key, "failed": f"Model.from_urdf: {str(exc).splitlines()[0][:200]}"}
            res = subprocess.CompletedProcess([], 0)
        else:
            res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(urdf), *opts, "--out", tmp],
                                 cwd=ROOT, capture_output=True, text=True)
        t_gen = time.perf_counter() - t0
        if res.returncode != 0:
            lines = res.stderr.strip().splitlines() or ["(no message)"]
            msg = next((ln for ln in lines if "error" in ln), lines[-1])
            msg = msg.replace("python -m codegen: error: ", "").replace(str(urdf), rel)[:300]
            if res.returncode == 2:  # the reader's refusal: one line naming the element
                return {"robot": key, "refused": msg}
            return {"robot": key, "failed": f"codegen exit status {res.returncode}: {lines[-1][:300]}"}
        cbytes = sum(p.stat().st_size for p in Path(tmp).glob("*.c"))
        t0 = time.perf_counter()
        if not from_urdf:
            try:
                model = Model.load(tmp, opt=opt)
            except Exception as exc:  # noqa: BLE001 -- a row of the table, not a crash of the run
                return {"robot": key, "failed": f"Model.load: {str(exc).splitlines()[0][:200]}"}
        t_cc = time.perf_counter() - t0
        rng = np.random.default_rng(_seed(key))
        note = ""
        coupled = bool(model.manifest.get("mimic"))
        try:
            pin.buildModelFromUrdf(str(urdf), mimic=coupled)
            pin_mimic = coupled
        except Exception as exc:  # noqa: BLE001 -- Pinocchio's mimic=True refusal: project instead
            pin_mimic = False
            note = ("Pinocchio's mimic=True refuses the file (" + str(exc).splitlines()[0][:80] +
                    "): compared with mimic=False through the couplings")
        pose = None
        try:
            if "--root" in opts:
                from .reroot import compare_exported, relative_pose_errors

                exported = Path(tmp) / f"{model.name}.urdf"
                err = compare_exported(model, exported, True, rng)
                pose = relative_pose_errors(model.manifest, urdf, exported, True, rng)
                note = f"re-rooted: relative link poses vs the original {pose:.1e}"
            else:
                err = compare(model, urdf, pin_mimic, rng)
        except Exception as exc:  # noqa: BLE001 -- an order mismatch or a Pinocchio error: a row
            return {"robot": key, "failed": f"comparison: {str(exc)[:200]}"}
    if model.singular_mass_matrix:
        note = "; ".join(filter(None, [note, "M is singular (no armature): M, h and g refused, as Pinocchio's M is "
                                             "singular too"]))
    row = {"robot": key, "nv": model.nv, "points": len(model.points), "gen": t_gen, "bytes": cbytes,
           "cc": t_cc, "err": err, "note": note,
           "kernels": "from_urdf" if from_urdf else model.manifest.get("kernel_code", "straight")}
    if pose is not None:
        row["pose"] = pose
    return row


def _bad(r: dict, tol: float) -> str:
    """Why a row fails the check, or ''."""
    if "failed" in r:
        return r["failed"]
    if "err" in r and max(r["err"].values()) > tol:
        return f"max error {max(r['err'].values()):.3g} > {tol:g}"
    if r.get("pose", 0.0) > tol:
        return f"relative link poses differ from the original's by {r['pose']:.3g} > {tol:g}"
    return ""


def _rooted(spec: str) -> tuple[str, str]:
    """FILE=LINK (FILE relative to example-robot-data's robots/) -> (FILE, LINK)."""
    path, _, link = spec.partition("=")
    if not path or not link:
        raise argparse.ArgumentTypeError(f"expected FILE=LINK, got {spec!r}")
    return path, link


def main(argv=None) -> int:
    ap = Parser(prog="PYTHONPATH=tests python -m oracles.corpus", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="markdown file to write")
    ap.add_argument("--opt", default="-O1", choices=("-O0", "-O1", "-O2", "-O3", "-Os"),
                    help="optimisation flag of the compile (default -O1)")
    ap.add_argument("--only", default="", help="only the URDFs whose path contains this")
    ap.add_argument("--skip", action="append", default=[], metavar="SUBSTRING",
                    help="do not run the URDFs whose path contains this (repeatable): a row says so")
    ap.add_argument("--rows", help="JSON-lines file of finished rows: appended to, and the robots it "
                    "holds are not run again (resumes an interrupted run)")
    ap.add_argument("--jobs", type=int, default=1, help="rows run at once, each in its own process (default 1)")
    ap.add_argument("--check", action="store_true",
                    help=f"exit status 1 if a row fails: an error above {TOL:g}, or anything but a "
                    "clear refusal by the reader (the CI's use)")
    ap.add_argument("--from-urdf", action="store_true",
                    help="each row by Model.from_urdf (the reader's table on the runtime's loops: no codegen, "
                    "no compiler) instead of codegen and Model.load")
    ap.add_argument("--kernels", choices=("auto", "straight", "loops", "folded"), default="auto",
                    help="codegen's --kernels for every row (default auto, codegen's own default); each row's "
                    "options then end with it")
    ap.add_argument("--rooted", action="append", default=[], type=_rooted, metavar="FILE=LINK",
                    help="also a row of FILE (under example-robot-data's robots/) re-rooted at LINK "
                    "(repeatable; run whatever --only and --skip say)")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"argument --jobs: must be >= 1, got {args.jobs}")
    base = robots_dir()
    if base is None:
        print("PYTHONPATH=tests python -m oracles.corpus: error: example-robot-data is not installed "
              "(pip install example-robot-data)", file=sys.stderr)
        return 2
    for path, _ in args.rooted:
        if not (base / path).is_file():
            ap.error(f"argument --rooted: no file {path!r} under {base}")
    # a private cache: every model compiled afresh, so the compile times are real
    cache = tempfile.mkdtemp(prefix="drm-corpus-")
    os.environ["DRM_KERNELS_CACHE"] = cache
    files = [u for u in sorted(base.rglob("*.urdf")) if args.only in str(u.relative_to(base))]
    todo = []  # (key, urdf, options)
    if args.kernels != "auto" and args.from_urdf:
        ap.error("--kernels: codegen's option; --from-urdf runs no codegen")
    mode = [] if args.kernels == "auto" else ["--kernels", args.kernels]
    for u in files:
        rel = str(u.relative_to(base))
        for opts in [[], *VARIANTS.get(rel, [])]:
            todo.append((" ".join([rel, *opts, *mode]), u, [*opts, *mode]))
    asked = set()
    for path, link in args.rooted:
        asked.add(" ".join([path, "--root", link, *mode]))
        todo.append((" ".join([path, "--root", link, *mode]), base / path, ["--root", link, *mode]))
    done = {}
    if args.rows and Path(args.rows).exists():
        for line in Path(args.rows).read_text().splitlines():
            r = json.loads(line)
            done[r["robot"]] = r
    rows = {}
    for key, _, _ in todo:
        if key in done:
            rows[key] = done[key]
        elif any(k in key for k in args.skip) and key not in asked:
            rows[key] = {"robot": key, "skip": "not run (--skip)"}
    run = [t for t in todo if t[0] not in rows]
    t_start = time.perf_counter()
    try:
        with concurrent.futures.ProcessPoolExecutor(args.jobs) as pool:
            futures = {pool.submit(_row, u, base, opts, args.opt, args.from_urdf): key for key, u, opts in run}
            for n, fut in enumerate(concurrent.futures.as_completed(futures), 1):
                r = fut.result()
                rows[r["robot"]] = r
                print(f"[{n}/{len(run)}, {time.perf_counter() - t_start:.0f} s] {r['robot']}: "
                      f"{_summary(r)}", file=sys.stderr, flush=True)
                if args.rows:
                    with open(args.rows, "a") as fh:
                        fh.write(json.dumps(r) + "\n")
                # the table so far, rewritten after every robot: an interrupted run still leaves its rows
                _write(args, [rows[k] for k, _, _ in todo if k in rows], len(todo))
        _write(args, [rows[k] for k, _, _ in todo], len(todo))
    except KeyboardInterrupt:
        print("PYTHONPATH=tests python -m oracles.corpus: interrupted; the rows finished are in " + args.out +
              (f" and {args.rows}" if args.rows else ""), file=sys.stderr)
        return 130
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    if args.check:
        bad = [(k, _bad(rows[k], TOL)) for k, _, _ in todo if _bad(rows[k], TOL)]
        for k, why in bad:
            print(f"PYTHONPATH=tests python -m oracles.corpus: FAILED {k}: {why}", file=sys.stderr)
        counts = {kind: sum(kind in r for r in rows.values()) for kind in ("err", "refused", "skip", "failed")}
        print(f"PYTHONPATH=tests python -m oracles.corpus: {counts['err']} compared (worst "
              f"{max((max(r['err'].values()) for r in rows.values() if 'err' in r), default=0):.2g}), "
              f"{counts['refused']} refused by the reader, {counts['skip']} not run, {len(bad)} failed; "
              f"{time.perf_counter() - t_start:.0f} s", file=sys.stderr)
        return 1 if bad else 0
    return 0


def _summary(r: dict) -> str:
    if "err" in r:
        return (f"nv {r['nv']}, {r['points']} points, {r.get('kernels', 'straight')} kernels, "
                f"max error {max(r['err'].values()):.2g}")
    return r.get("refused") or r.get("skip") or "FAILED: " + r["failed"]


def _write(args, rows: list, total: int) -> None:
    keys = ("M", "h", "g", "P", "J", "Jdqd", "com")
    flags = (f"{' --opt=' + args.opt if args.opt != '-O1' else ''}{' --only ' + args.only if args.only else ''}"
             f"{''.join(' --skip ' + k for k in args.skip)}{' --jobs ' + str(args.jobs) if args.jobs > 1 else ''}"
             f"{' --rows ' + Path(args.rows).name if args.rows else ''}{' --from-urdf' if args.from_urdf else ''}"
             f"{''.join(f' --rooted {p}={k}' for p, k in args.rooted)}")
    out = [
        f"Measured {datetime.date.today().isoformat()} with `PYTHONPATH=tests python -m oracles.corpus --out {args.out}{flags}`"
        f" (3 random q in [-1, 1]^nv; errors max |a - b| / max(max |b|, 1)); "
        f"{sum(r.get('skip') != 'not run (--skip)' for r in rows)} of {total} rows run.",
        "",
        "| robot (and codegen options) | nv | points | kernels | codegen s | C bytes | compile s (" + args.opt + ") | "
        "max error (M, h, g, P, J, J'q', COM) | note |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "err" in r:
            worst = max(r["err"].values())
            each = ", ".join(f"{r['err'][k]:.0e}" for k in keys)
            out.append(f"| {r['robot']} | {r['nv']} | {r['points']} | {r.get('kernels', 'straight')} | {r['gen']:.1f} | "
                       f"{r['bytes']} | "
                       f"{r['cc']:.1f} | {worst:.1e} ({each}) | {r.get('note', '')} |")
        elif "failed" in r:
            out.append(f"| {r['robot']} | | | | | | | | **FAILED**: {r['failed']} |")
        else:
            out.append(f"| {r['robot']} | | | | | | | | {r.get('refused') or r.get('skip')} |")
    Path(args.out).write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())

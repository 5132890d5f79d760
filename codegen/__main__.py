"""``python -m codegen [--out DIR] [MODEL ...]``: write the generated C of every built-in model.

``python -m codegen --urdf FILE --out DIR [--name NAME] [--root LINK] [--point NAME=LINK[:x,y,z]]
... [--mimic coupled|independent|refuse] [--armature VALUE]``: the same files for any robot, read from
a URDF (codegen/urdf_read.py, docs/urdf.md), written into DIR itself.

Either writes only into a new or empty folder, or one codegen wrote (its manifest.json lists its
files); ``--force`` overwrites any other."""
from __future__ import annotations

import argparse
import importlib.util
import sys
import time
import warnings

from .models import MODELS

PROG = "python -m codegen"


def _point(spec: str) -> tuple[str, str, tuple[float, float, float]]:
    """NAME=LINK[:x,y,z] -> (name, link, offset)."""
    if "=" not in spec:
        raise argparse.ArgumentTypeError(f"{spec!r}: expected NAME=LINK[:x,y,z]")
    name, rest = spec.split("=", 1)
    link, _, xyz = rest.partition(":")
    offset = (0.0, 0.0, 0.0)
    if xyz:
        try:
            offset = tuple(float(v) for v in xyz.split(","))
        except ValueError:
            offset = ()
        if len(offset) != 3:
            raise argparse.ArgumentTypeError(f"{spec!r}: the offset must be three numbers x,y,z")
    if not name or not link:
        raise argparse.ArgumentTypeError(f"{spec!r}: expected NAME=LINK[:x,y,z]")
    return name, link, offset


def _write(robot, out, **kw):
    """emit.generate(robot, out, **kw), a refusal or an OS error printed as one line: the folder
    written, or None."""
    from . import emit  # after main's check that CasADi is there

    try:
        return emit.generate(robot, out, **kw)
    except ValueError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"{PROG}: error: {_os_error(exc)}", file=sys.stderr)
    return None


def _os_error(exc: OSError) -> str:
    """One line for a folder or file codegen cannot write: the path and the reason."""
    return f"{exc.filename}: {exc.strerror}" if exc.filename else str(exc)


def _urdf(args, ap, emit) -> int:
    from .urdf_read import UrdfError, read_urdf

    if args.models:
        ap.error("--urdf takes no model names")
    if args.out is None:
        ap.error("--urdf needs --out DIR")
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            robot = read_urdf(args.urdf, name=args.name, points=args.point, mimic=args.mimic,
                              armature=args.armature, root=args.root)
        except (UrdfError, ValueError) as exc:
            print(f"{PROG}: error: {exc}", file=sys.stderr)
            return 2
    for w in caught:
        print(f"{PROG}: warning: {w.message}", file=sys.stderr)
    code = emit.kernel_code(robot, args.kernels)
    path = _write(robot, args.out, flat=True, code=args.kernels, force=args.force)
    if path is None:
        return 2
    print(f"{robot.name}: nv = {robot.nv}, {len(robot.points)} points, {code} kernels; wrote {path} in "
          f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
    singular = robot.singular_mass_matrix()
    if singular:
        print(f"{PROG}: note: M is singular: coordinates {', '.join(singular['coordinates'])} move no mass and no "
              "inertia; Model.load(DIR) gives this folder's kinematics, Jacobians, J'q' and RME, and refuses M, h, "
              "g, the DME and the DRM (--armature VALUE makes M definite)", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    if importlib.util.find_spec("casadi") is None:  # emit traces the kernels with CasADi
        print(f"{PROG}: error: needs the codegen extra (casadi missing): pip install 'drm-kernels[codegen]'",
              file=sys.stderr)
        return 2
    from . import emit

    ap = argparse.ArgumentParser(prog=PROG, description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="*", help=f"models to generate (default: all of {sorted(MODELS)})")
    ap.add_argument("--out", default=None, help="output folder (default: generated)")
    ap.add_argument("--urdf", metavar="FILE", help="generate a model from this URDF into --out DIR")
    ap.add_argument("--name", help="the URDF model's name (default: the robot's, as a C identifier)")
    ap.add_argument("--point", metavar="NAME=LINK[:x,y,z]", action="append", default=[], type=_point,
                    help="an extra named point, offset [m] in LINK's frame (repeatable)")
    ap.add_argument("--mimic", choices=("coupled", "independent", "refuse"), default="coupled",
                    help="URDF mimic joints: follow their source (default), free coordinates, or an error")
    ap.add_argument("--root", metavar="LINK",
                    help="the link welded to the world (default: the URDF's root); the joints on the "
                    "path to it are reversed (docs/urdf.md, Re-rooting)")
    ap.add_argument("--armature", type=float, default=0.0, metavar="VALUE",
                    help="added to M's diagonal [kg m^2 or kg]: makes M definite where a coordinate moves no mass")
    ap.add_argument("--force", action="store_true",
                    help="write into a folder that holds files codegen did not write (default: refuse)")
    ap.add_argument("--kernels", choices=emit.CODES, default="auto",
                    help="with --urdf: M, h, g and the Jacobians as CasADi's straight-line C, as loops over "
                    "a written table (runtime/tree.c; the gradients in forward mode), folded (codegen/folded.py: "
                    "per-joint C with each joint's constants folded, the recursion unrolled; the gradients as "
                    f"loops), or auto (default: {emit.AUTO_RULE})")
    args = ap.parse_args(argv)
    if args.urdf is not None:
        return _urdf(args, ap, emit)
    out = "generated" if args.out is None else args.out
    names = args.models or list(MODELS)
    for name in names:
        if name not in MODELS:
            ap.error(f"unknown model {name!r}; choose from {sorted(MODELS)}")
    for name in names:
        t0 = time.perf_counter()
        path = _write(MODELS[name](), out, code=args.kernels, force=args.force)
        if path is None:
            return 2
        print(f"{name}: wrote {path} in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

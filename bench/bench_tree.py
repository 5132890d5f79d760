"""bench_tree.py: runtime/tree.c's looped CRBA and RNEA against the straight-line kernels and Pinocchio,
across robot sizes.

    python -m bench.bench_tree --pin-obj OBJ --rt-objs "OBJ ..." --pin-libs "FLAGS" [--robots a,b]
        [--straight a,b] [--reps 15] [--ms 10] [--cxx c++] [--cc cc]

`make bench-tree` passes the objects and flags bench/bench.mk builds. For every robot (bench_scaling's
list: double pendulum, UR5, Panda, the paper humanoid, iCub reduced, Talos) this

1. writes its tree table and its bodies function (codegen/tree.py) into bench/bin/tree/<robot>/
   from the same description as its straight-line C (bench_scaling's options: Panda's and Talos's
   mimic joints independent);
2. compiles runtime/tree.c, the table and the bodies function at `cc -O2` (wall time and sizes, each
   run; no cache);
3. for the robots in --straight (default: those whose straight-line object is in bench_scaling's
   cache, bench/bin/scaling/obj/), links the straight-line model too (compiling it if its object is
   missing: the large robots' straight-line C compiles for many minutes; leave them out of --straight
   to skip);
4. links bench/bin/bench_tree_run and runs it once per robot: the check (tree vs Pinocchio and vs
   the kernels, exit 1 past 1e-12), then the interleaved timing; prints one table and writes
   bench/bin/tree/tree.json.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from bench import bench_scaling as bs

ROOT = bs.ROOT
TREE = ROOT / "bench" / "bin" / "tree"
QUANTITIES = ["M", "h", "g", "M+h+g"]


def robot_of(name: str):
    """The Robot the straight-line C of ``name`` was generated from (bench_scaling's options)."""
    spec = bs.ROBOTS[name]
    if spec is None:
        from codegen.models import MODELS

        return MODELS[name]()
    from codegen.urdf_read import read_urdf

    urdf, opts = spec
    mimic = opts[opts.index("--mimic") + 1] if "--mimic" in opts else "coupled"
    return read_urdf(bs.ERD / urdf, name=name, mimic=mimic)


def _text_bytes(obj: Path) -> int:
    """The object's .text size (`size`'s first column)."""
    out = subprocess.run(["size", str(obj)], capture_output=True, text=True, check=True).stdout.splitlines()
    return int(out[1].split()[0])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pin-obj", required=True)
    ap.add_argument("--rt-objs", required=True)
    ap.add_argument("--pin-libs", required=True)
    ap.add_argument("--robots", default=",".join(bs.ROBOTS))
    ap.add_argument("--straight", default=None, help="robots to time the straight-line kernels of "
                    "(default: those with a cached object)")
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--ms", type=float, default=10.0)
    ap.add_argument("--cxx", default=os.environ.get("CXX", "c++"))
    ap.add_argument("--cc", default=os.environ.get("CC", "cc"))
    args = ap.parse_args(argv)
    names = [n for n in args.robots.split(",") if n]
    for n in names:
        if n not in bs.ROBOTS:
            print(f"bench_tree: unknown robot {n!r} (known: {', '.join(bs.ROBOTS)})", file=sys.stderr)
            return 2
    if args.straight is None:
        straight = [n for n in names if (bs.SCALING / "obj" / f"{n}.o").exists()]
    else:
        straight = [n for n in args.straight.split(",") if n]
    # bench_scaling's folder of a robot holds what codegen's defaults write: from nv 24 on that is the
    # looped kernels themselves (their own drm_tree table, which would clash with the one written
    # here), so those robots have no straight-line column
    for n in list(straight):
        bs.ensure_generated(n)
        if bs.kernel_code(n) != "straight":
            print(f"bench_tree: {n}: codegen writes looped kernels for it; no straight-line column", file=sys.stderr)
            straight.remove(n)
    TREE.mkdir(parents=True, exist_ok=True)
    flags = [args.cc, *bs.CFLAGS]

    # the loops, compiled once: their size does not depend on the robot
    rt = TREE / "tree.o"
    t0 = time.monotonic()
    subprocess.run([*flags, f"-I{ROOT / 'runtime'}", "-c", str(ROOT / "runtime" / "tree.c"), "-o", str(rt)], check=True)
    loops = {"seconds": round(time.monotonic() - t0, 2), "c_bytes": (ROOT / "runtime" / "tree.c").stat().st_size,
             "text_bytes": _text_bytes(rt)}
    # (timed and sized only: the runtime's objects, linked below, hold tree.c already)
    objs, info = [], {}
    record = json.loads((bs.SCALING / "compile.json").read_text()) if (bs.SCALING / "compile.json").exists() else {}
    for n in names:
        d = TREE / n
        t0 = time.monotonic()
        from codegen.tree import write_bodies, write_tree

        robot = robot_of(n)
        src = write_tree(robot, d)
        gen_s = time.monotonic() - t0
        t0 = time.monotonic()
        bsrc = write_bodies(robot, d)
        bgen_s = time.monotonic() - t0
        bobj = d / f"{n}_tree_bodies.o"
        t0 = time.monotonic()
        subprocess.run([*flags, f"-I{d}", "-c", str(bsrc), "-o", str(bobj)], check=True)
        bcc_s = time.monotonic() - t0
        obj = d / f"{n}_tree.o"
        t0 = time.monotonic()
        subprocess.run([*flags, f"-I{ROOT / 'runtime'}", f"-I{d}", "-c", str(src), "-o", str(obj)], check=True)
        info[n] = {"table_c_bytes": src.stat().st_size, "table_cc_s": round(time.monotonic() - t0, 2),
                   "table_gen_s": round(gen_s, 2), "table_text_bytes": _text_bytes(obj),
                   "table_data_bytes": int(subprocess.run(["size", str(obj)], capture_output=True, text=True,
                                                          check=True).stdout.splitlines()[1].split()[1]),
                   "bodies_c_bytes": bsrc.stat().st_size, "bodies_gen_s": round(bgen_s, 2),
                   "bodies_cc_s": round(bcc_s, 2), "bodies_text_bytes": _text_bytes(bobj)}
        objs += [obj, bobj]
        if n in straight:
            objs += bs.compile_model(n, args.cc, record)
            md = bs.model_dir(n)
            info[n]["straight_c_bytes"] = sum(f.stat().st_size for f in md.glob("*.c"))
            secs = [record.get(str(f.relative_to(ROOT)), {}).get("seconds") for f in md.glob("*.c")]
            info[n]["straight_cc_s"] = None if None in secs else round(sum(secs), 1)
        else:
            md = bs.model_dir(n)
            info[n]["straight_c_bytes"] = (sum(f.stat().st_size for f in md.glob("*.c"))
                                           if (md / "manifest.json").exists() and bs.kernel_code(n) == "straight"
                                           else None)
            info[n]["straight_cc_s"] = None
    (bs.SCALING / "compile.json").write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")

    # the registry: every robot's tree, and its straight-line model where linked
    reg_c = TREE / "registry.c"
    lines = ['#include "drm.h"', '#include "tree.h"', "",
             "struct bench_tree_entry { const char *name; const drm_model *(*model)(void); "
             "const drm_tree *(*tree)(void); drm_eval_fn bodies; drm_work_fn bodies_work; };"]
    for n in names:
        lines.append(f"const drm_tree *drm_tree_{n}_get(void);")
        lines.append(f"int {n}_tree_bodies(const double **arg, double **res, drm_int *iw, double *w, int mem);")
        lines.append(f"int {n}_tree_bodies_work(drm_int *sz_arg, drm_int *sz_res, drm_int *sz_iw, drm_int *sz_w);")
        if n in straight:
            lines.append(f"const drm_model *drm_model_{n}_get(void);")
    lines.append("extern const struct bench_tree_entry bench_tree_models[];")
    lines.append("const struct bench_tree_entry bench_tree_models[] = {")
    for n in names:
        lines.append(f'  {{"{n}", {f"drm_model_{n}_get" if n in straight else "0"}, drm_tree_{n}_get, '
                     f'{n}_tree_bodies, {n}_tree_bodies_work}},')
    lines += ["  {0, 0, 0, 0, 0}", "};", ""]
    reg_c.write_text("\n".join(lines))
    reg = TREE / "registry.o"
    subprocess.run([*flags, f"-I{ROOT / 'runtime'}", "-c", str(reg_c), "-o", str(reg)], check=True)
    exe = ROOT / "bench" / "bin" / "bench_tree_run"
    subprocess.run([args.cxx, "-o", str(exe), args.pin_obj, str(reg), *args.rt_objs.split(), *map(str, objs),
                    *args.pin_libs.split()], check=True)

    rows: dict[str, dict] = {}
    for n in names:
        urdf = bs.model_dir(n) / f"{n}.urdf"
        p = subprocess.run([str(exe), n, "--urdf", str(urdf), "--reps", str(args.reps), "--ms", str(args.ms), "--tsv"],
                           capture_output=True, text=True)
        print("\n".join(line for line in p.stdout.splitlines() if not line.startswith("tsv")))
        if p.returncode != 0:
            print(p.stderr)
            print(f"bench_tree: bench_tree_run failed on {n}", file=sys.stderr)
            return 1
        r = rows.setdefault(n, {"kernels": {}, **info[n]})
        for line in p.stdout.splitlines():
            if line.startswith("tsv\t"):
                _, _, nv, q, tree, sl, pin, hyb = line.split("\t")
                r["nv"] = int(nv)
                r["kernels"][q] = {"tree": float(tree), "straight": float(sl), "pin": float(pin), "hybrid": float(hyb)}

    print(f"\nbench_tree: ns per call (median of {args.reps} interleaved reps), tree = runtime/tree.c's loops, "
          "SL = the straight-line kernel, Pin. = Pinocchio's fastest way")
    print(f"  loops (runtime/tree.c): {loops['c_bytes']} bytes of C, .text {loops['text_bytes']} bytes, "
          f"cc -O2 {loops['seconds']} s")
    hdr = f"  {'robot':<16} {'nv':>3} " + " ".join(f"{q + ' tree':>11} {'hyb':>8} {'SL':>8} {'Pin.':>8} {'t/SL':>6} "
                                                    f"{'t/Pin':>6} {'y/Pin':>6}" for q in QUANTITIES)
    print(hdr + f" {'table B':>8} {'table s':>7} {'bodies B':>9} {'bodies s':>8} {'SL MB':>6} {'SL s':>6}")
    for n in names:
        r = rows[n]
        cells = []
        for q in QUANTITIES:
            k = r["kernels"][q]
            cells.append(f"{k['tree']:11.1f} {k['hybrid']:8.1f} {k['straight']:8.1f} {k['pin']:8.1f} "
                         f"{k['tree'] / k['straight']:6.3f} {k['tree'] / k['pin']:6.3f} {k['hybrid'] / k['pin']:6.3f}")
        slb = "?" if r["straight_c_bytes"] is None else f"{r['straight_c_bytes'] / 1e6:.2f}"
        print(f"  {n:<16} {r['nv']:>3} " + " ".join(cells) +
              f" {r['table_c_bytes']:>8} {r['table_cc_s']:>7} {r['bodies_c_bytes']:>9} {r['bodies_cc_s']:>8} {slb:>6} "
              f"{str(r['straight_cc_s']):>6}")
    (TREE / "tree.json").write_text(json.dumps({"loops": loops, "robots": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""bench_scaling.py: ns per call against nv, ours and Pinocchio's, for robots across sizes.

    python -m bench.bench_scaling --pin-obj OBJ --rt-objs "OBJ ..." --pin-libs "FLAGS" [--robots a,b]
        [--reps 7] [--ms 5] [--out bench/bin/scaling.png] [--cxx c++] [--cc cc]

`make bench-scaling` (part of `make bench`) passes the objects and flags bench/bench.mk builds for
bench_pinocchio. For every robot this

1. generates its C out of tree with codegen's defaults (`python -m codegen --urdf FILE --out
   bench/bin/scaling/<robot>`, the URDF from example-robot-data; the in-tree `humanoid_r_toe` is
   used as it is), copying over only the files whose bytes changed, so that an unchanged robot
   compiles nothing;
2. compiles its C once at bench_kernels' flags (`cc -O2`) into bench/bin/scaling/obj/, and
   records the wall time of each compile and the size of the C (bench/bin/scaling/compile.json:
   a cached object keeps the time of the compile that made it);
3. links bench/bin/bench_pinocchio_scaling: bench_pinocchio's Pinocchio object, a registry of these
   models, the runtime;
4. runs it once per robot (`--tsv`), the check against Pinocchio first (exit 1 if it fails), and
   reads its medians: M, h, g, all J (the `jacobians` kernel) and the combined `dynamics` call,
   ours (the CasADi function) and Pinocchio's fastest way, plus ours through `drm_kernel_eval`.

It prints the table nv against ns, marks the goals per row (each of M, h, g, all J
<= 0.3x Pinocchio, combined <= 0.5x; the checked call within 10 % of the direct one) and writes
the plot (ns against nv, log-log, ours solid, Pinocchio dashed). Every timing run is one process;
the two sides are interleaved inside it, so the ratios of a row come from one run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCALING = ROOT / "bench" / "bin" / "scaling"
ERD = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"

# name -> (URDF under example-robot-data's robots/ and codegen options) or None: in generated/
ROBOTS: dict[str, tuple[str, list[str]] | None] = {
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", []),
    # (the 4-link arm is left out: its gravity is in its plane, and bench_pinocchio keeps Pinocchio's
    # default -z gravity, so g cannot be compared; the double pendulum covers that size)
    "ur5": ("ur_description/urdf/ur5_robot.urdf", []),
    "panda": ("panda_description/urdf/panda.urdf", ["--mimic", "independent"]),  # its second finger
    "humanoid_r_toe": None,
    "icub": ("icub_description/robots/icub_reduced.urdf", []),
    # bench_pinocchio loads URDFs without mimic: the 12 mimic joints are free coordinates there
    "talos": ("talos_data/robots/talos_full_v2.urdf", ["--mimic", "independent"]),
    "tiago_dual": ("tiago_description/robots/tiago_dual.urdf", []),  # nv 101, no mimic joints
}
QUANTITIES = ["M", "h", "g", "all J", "combined"]
# the kernel modes a robot is generated in: "auto" (codegen's default) under the robot's name,
# any other (python -m codegen --kernels MODE) under <robot>_<SUFFIX[MODE]>
MODES = ("auto", "straight", "loops", "folded")
SUFFIX = {"straight": "st", "loops": "lp", "folded": "fd"}
CFLAGS = ["-O2", "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Wno-unused-parameter"]
# where a missed goal's measurement says why the generated code cannot meet it and what would
WHY = "the goals, and what the table compares: bench/README.md, bench-scaling"

def robot_of(name: str) -> tuple[str, str]:
    """(robot, mode) of a generated model's name: <robot> (auto) or <robot>_<suffix>"""
    for mode, suf in SUFFIX.items():
        if name.endswith("_" + suf) and name[:-len(suf) - 1] in ROBOTS:
            return name[:-len(suf) - 1], mode
    return name, "auto"


def model_name(robot: str, mode: str) -> str:
    return robot if mode == "auto" else f"{robot}_{SUFFIX[mode]}"


def model_dir(name: str) -> Path:
    robot, mode = robot_of(name)
    return ROOT / "generated" / name if ROBOTS[robot] is None and mode == "auto" else SCALING / name


def _generate_builtin(robot: str, mode: str, out: str) -> None:
    """a built-in model (codegen/models.py) in another mode, under its bench name"""
    import dataclasses

    from codegen import emit
    from codegen.models import MODELS

    desc = dataclasses.replace(MODELS[robot](), name=model_name(robot, mode))
    emit.generate(desc, out, flat=True, code=mode, force=True)


def ensure_generated(name: str) -> None:
    """(Re)generate the robot's folder with codegen's defaults (``--kernels auto``: the looped kernels
    from nv 24 on) into a temporary folder, and copy over only the files whose bytes changed (and
    drop those codegen no longer writes), so that compile_model's time stamps recompile only what
    changed: a robot whose description and codegen are unchanged compiles nothing."""
    import filecmp
    import shutil
    import tempfile

    robot, mode = robot_of(name)
    spec = ROBOTS[robot]
    d = model_dir(name)
    if spec is None and mode == "auto":
        return
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        if spec is None:
            _generate_builtin(robot, mode, tmp)
        else:
            urdf, opts = spec
            subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(ERD / urdf), "--name", name, *opts,
                            "--kernels", mode, "--out", tmp], check=True, cwd=ROOT, capture_output=True)
        d.mkdir(parents=True, exist_ok=True)
        new = {p.name for p in Path(tmp).iterdir()}
        changed = [f for f in sorted(new) if not (d / f).exists() or not filecmp.cmp(Path(tmp) / f, d / f, shallow=False)]
        for f in changed:
            shutil.copyfile(Path(tmp) / f, d / f)
        for old in sorted(p for p in d.iterdir() if p.name not in new):
            old.unlink()
    if changed:
        print(f"  generated {name} ({kernel_code(name)} kernels) in {time.monotonic() - t0:.1f} s: "
              f"{len(changed)} files changed")


def kernel_code(name: str) -> str:
    """"straight" or "loops": what codegen wrote for the robot (its manifest)"""
    return json.loads((model_dir(name) / "manifest.json").read_text()).get("kernel_code", "straight")


def write_points(name: str) -> Path:
    d = model_dir(name)
    pts = json.loads((d / "manifest.json").read_text())["points"]
    path = SCALING / f"{name}.points"
    path.write_text("".join(f"{p['name']} {p['link']} {' '.join(repr(float(x)) for x in p['offset'])}\n"
                            for p in pts))
    return path


def compile_model(name: str, cc: str, record: dict) -> list[Path]:
    d = model_dir(name)
    objs = []
    for src in sorted(d.glob("*.c")):
        obj = SCALING / "obj" / f"{src.stem}.o"
        objs.append(obj)
        key = str(src.relative_to(ROOT))
        if obj.exists() and obj.stat().st_mtime >= src.stat().st_mtime:
            record.setdefault(key, {"seconds": None, "bytes": src.stat().st_size, "flags": None})
            continue
        obj.parent.mkdir(parents=True, exist_ok=True)
        t0 = time.monotonic()
        subprocess.run([cc, *CFLAGS, f"-I{ROOT / 'runtime'}", f"-I{d}", "-c", str(src), "-o", str(obj)], check=True)
        record[key] = {"seconds": round(time.monotonic() - t0, 2), "bytes": src.stat().st_size,
                       "flags": " ".join([cc, *CFLAGS])}
        print(f"  compiled {key} ({src.stat().st_size / 1e6:.2f} MB) in {record[key]['seconds']} s")
    return objs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pin-obj", required=True, help="bench_pinocchio's Pinocchio object (bench.mk builds it)")
    ap.add_argument("--rt-objs", required=True, help="the runtime's objects, space-separated")
    ap.add_argument("--pin-libs", required=True, help="Pinocchio's link flags")
    ap.add_argument("--robots", default=",".join(ROBOTS), help=f"comma-separated subset of {','.join(ROBOTS)}")
    ap.add_argument("--modes", default="auto,folded",
                    help=f"comma-separated kernel modes, each robot generated in each (of {','.join(MODES)}); "
                    "a mode the robot cannot take (a walker model's loops) is left out")
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--ms", type=float, default=5.0)
    ap.add_argument("--cxx", default=os.environ.get("CXX", "c++"))
    ap.add_argument("--cc", default=os.environ.get("CC", "cc"))
    ap.add_argument("--out", default=str(ROOT / "bench" / "bin" / "scaling.png"))
    args = ap.parse_args(argv)
    robots = [n for n in args.robots.split(",") if n]
    modes = [m for m in args.modes.split(",") if m]
    for n in robots:
        if n not in ROBOTS:
            print(f"bench_scaling: unknown robot {n!r} (known: {', '.join(ROBOTS)})", file=sys.stderr)
            return 2
    for m in modes:
        if m not in MODES:
            print(f"bench_scaling: unknown mode {m!r} (known: {', '.join(MODES)})", file=sys.stderr)
            return 2
    names = [model_name(r, m) for r in robots for m in modes]
    SCALING.mkdir(parents=True, exist_ok=True)
    rec_path = SCALING / "compile.json"
    record = json.loads(rec_path.read_text()) if rec_path.exists() else {}
    objs: list[Path] = []
    for n in names:
        ensure_generated(n)
        write_points(n)
        objs += compile_model(n, args.cc, record)
    rec_path.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")

    # the registry of these models: bench_pinocchio.cpp with BENCH_PIN_REGISTRY
    reg = SCALING / "obj" / "registry.o"
    models = " ".join(f"X({n})" for n in names)
    subprocess.run([args.cxx, "-O2", "-std=c++17", f"-I{ROOT / 'runtime'}", "-DBENCH_PIN_REGISTRY",
                    f"-DDRM_BENCH_MODELS={models}", "-c", str(ROOT / "bench" / "bench_pinocchio.cpp"), "-o", str(reg)],
                   check=True)
    exe = ROOT / "bench" / "bin" / "bench_pinocchio_scaling"
    subprocess.run([args.cxx, "-o", str(exe), args.pin_obj, str(reg), *args.rt_objs.split(), *map(str, objs),
                    *args.pin_libs.split()], check=True)

    rows: dict[str, dict] = {}
    for n in names:
        d = model_dir(n)
        urdf = d / f"{n}.urdf"
        p = subprocess.run([str(exe), n, "--urdf", str(urdf), "--points", str(SCALING / f"{n}.points"),
                            "--reps", str(args.reps), "--ms", str(args.ms), "--tsv"],
                           capture_output=True, text=True)
        if p.returncode != 0:
            print(p.stdout + p.stderr)
            print(f"bench_scaling: bench_pinocchio failed on {n}", file=sys.stderr)
            return 1
        for line in p.stdout.splitlines():
            if line.startswith("tsv\t"):
                _, name, nv, np_, q, ours, pin, chk = line.split("\t")
                r = rows.setdefault(name, {"nv": int(nv), "points": int(np_), "kernels": {}})
                r["kernels"][q] = {"ours": float(ours), "pin": float(pin), "checked": float(chk)}
        csize = sum(f.stat().st_size for f in d.glob("*.c"))
        rows[n]["c_bytes"] = csize
        rows[n]["code"] = kernel_code(n)
        secs = [record.get(str(f.relative_to(ROOT)), {}).get("seconds") for f in d.glob("*.c")]
        rows[n]["compile_s"] = None if None in secs else round(sum(secs), 1)

    print("\nbench_scaling: ns per call against nv (median of interleaved reps, one process per robot and mode); "
          "ours = the kernel through the table's pointer, Pin. = Pinocchio's fastest way (bench_pinocchio's table)")
    print("  goals: (1) every kernel <= 1.0x Pinocchio at every size; (2) every kernel <= 0.5x for nv <= 44; "
          "(3) the paper humanoid's M, h and all J <= 0.3x; (b) the paper humanoid's combined call <= 800 ns and "
          "below its parts called in sequence; (c) Talos's C <= 1.5 MB, compiled in <= 15 s; (d) the checked call "
          "within 10 % of the direct one")
    hdr = f"  {'model':<20} {'nv':>3} {'pts':>4} {'kernels':>8} " + " ".join(f"{q + ' ours':>12} {'Pin.':>8} {'ratio':>6}"
                                                                         for q in QUANTITIES)
    print(hdr + f" {'C MB':>6} {'cc s':>6}  goal (1)  goal (2)  goal (3)")
    goals = {1: True, 2: True, 3: True}

    def mark(ok):
        return "n/a" if ok is None else ("met" if ok else "missed")

    for n in names:
        r = rows[n]
        k = r["kernels"]
        cells, ratios = [], {}
        for q in QUANTITIES:
            o, pn = k[q]["ours"], k[q]["pin"]
            ratios[q] = o / pn
            cells.append(f"{o:12.1f} {pn:8.1f} {ratios[q]:6.3f}")
        g1 = max(ratios.values()) <= 1.0
        g2 = max(ratios.values()) <= 0.5 if r["nv"] <= 44 else None
        g3 = max(ratios[q] for q in ("M", "h", "all J")) <= 0.3 if robot_of(n)[0].startswith("humanoid") else None
        r["goals"] = {"1": g1, "2": g2, "3": g3}
        for i, g in ((1, g1), (2, g2), (3, g3)):
            goals[i] = goals[i] and g is not False
        print(f"  {n:<20} {r['nv']:>3} {r['points']:>4} {r['code']:>8} " + " ".join(cells) +
              f" {r['c_bytes'] / 1e6:6.2f} {'?' if r['compile_s'] is None else r['compile_s']:>6}"
              f"  {mark(g1):>8}  {mark(g2):>8}  {mark(g3):>8}")
    # per robot and kernel, the fastest mode measured (what --kernels auto's rule is read from)
    if len(modes) > 1:
        print("\n  the fastest mode per robot and kernel (ratio to Pinocchio)")
        for rb in robots:
            best = []
            for q in QUANTITIES:
                cand = [(rows[model_name(rb, m)]["kernels"][q]["ours"] / rows[model_name(rb, m)]["kernels"][q]["pin"],
                         m if m != "auto" else f"auto={rows[model_name(rb, m)]['code']}")
                        for m in modes if model_name(rb, m) in rows]
                ratio, code = min(cand)
                best.append(f"{q} {code} {ratio:.3f}")
            print(f"  {rb:<16} " + "; ".join(best))
    print(f"\n  goal (1), every row: {mark(goals[1])}; goal (2), nv <= 44: {mark(goals[2])}; goal (3), the "
          f"humanoid: {mark(goals[3])}")
    print("\n  the checked call (drm_kernel_eval) against the direct one, goal (d): within 10 %")
    all_d = True
    for n in names:
        k = rows[n]["kernels"]
        parts = []
        for q in ("all J", "combined"):
            o, c = k[q]["ours"], k[q]["checked"]
            parts.append(f"{q}: {c:.1f} vs {o:.1f} ns ({c / o - 1:+.0%})")
            all_d = all_d and c <= 1.1 * o
        print(f"  {n:<16} " + "; ".join(parts))
    print(f"\n  goal (d) on these kernels: {'met' if all_d else 'MISSED'}")
    if not (all(goals.values()) and all_d):
        print(f"  {WHY}")
    # goal (b): the paper humanoid's combined call <= 800 ns and below its four parts called one
    # after another at each configuration (bench_pinocchio's "parts" row)
    for n in names:
        k = rows[n]["kernels"]
        if robot_of(n)[0].startswith("humanoid") and "parts" in k:
            c, s = k["combined"]["ours"], k["parts"]["ours"]
            print(f"  goal (b), {n}: dynamics {c:.1f} ns, its parts in sequence {s:.1f} ns: "
                  f"{'met' if c <= 800.0 and c < s else 'MISSED'} (<= 800 ns: {'yes' if c <= 800.0 else 'no'}; "
                  f"below the parts: {'yes' if c < s else 'no'})")
            if not (c <= 800.0 and c < s):
                print(f"  {WHY}")
    # goal (c): Talos's C <= 1.5 MB and its compile <= 15 s at the default flags (the sum of its
    # files' compiles at CFLAGS, one after another; runtime/tree.c, shared by every looped
    # model, is part of the runtime's objects)
    for n in names:
        if robot_of(n)[0] != "talos":
            continue
        r = rows[n]
        mb, cs = r["c_bytes"] / 1e6, r["compile_s"]
        ok = mb <= 1.5 and cs is not None and cs <= 15.0
        print(f"  goal (c), {n} ({r['code']} kernels): C {mb:.2f} MB, compile {'?' if cs is None else cs} s: "
              f"{'met' if ok else 'MISSED'}")
    (SCALING / "scaling.json").write_text(json.dumps(rows, indent=1) + "\n")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("bench_scaling: matplotlib missing: no plot")
        return 0
    fig, ax = plt.subplots(figsize=(7, 5))
    for mi, mode in enumerate(modes):
        ns = [model_name(rb, mode) for rb in robots if model_name(rb, mode) in rows]
        nvs = [rows[n]["nv"] for n in ns]
        for i, q in enumerate(QUANTITIES):
            col = f"C{i}"
            ax.plot(nvs, [rows[n]["kernels"][q]["ours"] for n in ns], ["o-", "^:", "v-.", "d-"][mi % 4], color=col,
                    label=f"{q} ours ({mode})")
            if mi == 0:
                ax.plot(nvs, [rows[n]["kernels"][q]["pin"] for n in ns], "s--", color=col, label=f"{q} Pinocchio")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("nv")
    ax.set_ylabel("ns per call")
    ax.set_title("generated C (solid) vs Pinocchio C++ (dashed)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"  plot: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

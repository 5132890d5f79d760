"""count_kernels.py: instructions and simulated cache misses per call, ours against Pinocchio's, for
bench-scaling's robots: counts, not timings, so that they hold on a loaded machine.

    python -m bench.count_kernels --count-obj OBJ --rt-objs "OBJ ..." --pin-libs "FLAGS" [--robots a,b]
        [--modes auto,folded] [--calls 16] [--phases] [--json FILE] [--cxx c++] [--cc cc]

`make bench-counts` (part of `make bench`) passes the objects and flags bench/bench.mk builds. For
every robot and mode it reuses bench-scaling's generation and compile cache under bench/bin/scaling/
(bench/bench_scaling.py's own functions: a robot whose C is unchanged compiles nothing), links
bench/bin/count_pinocchio (bench/count_pinocchio.cpp, compiled with bench-humanoid's Pinocchio
flags, a registry of the models, the runtime) and runs it twice per model under
``valgrind --tool=callgrind --cache-sim=yes``, with N and 2N calls per loop. Each loop (ours: M, h,
g, all J, the combined call through the table's pointer, as bench-scaling times them; Pinocchio: each
of the ways bench-scaling times) is its own function; callgrind_annotate's inclusive counts of it
are its calls' alone (the set-up, URDF parsing and the check left out), and the per-call figure is
the difference between the two runs over N: the steady state of a loop that calls one kernel over
and over, as the timed loops do, without the first call's cold caches. The program exits 1 when a
loop's instructions per call in the first run differ from the difference's by more than 1 %: then
the figure is not per call.

Pinocchio's column is its way with the fewest instructions per call (bench-scaling's is the fastest
in time; the way is named). Ours' code size is the machine code reachable from the kernel's exported
function (it and every function it calls, transitively, in the linked program; libm's sin and cos
left out), from nm -S and objdump -d. ``--phases`` adds, for each of our loops, the functions that
take the most of its instructions (self counts, the difference of two runs of that loop alone):
a folded kernel's parts (its inertias, forward kinematics, CRBA, RNEA, ...), a straight-line
kernel's CasADi body and libm.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from bench import bench_scaling as bs
from bench.profile_kernels import _annotate, _cache_config

ROOT = bs.ROOT
OUT = bs.ROOT / "bench" / "bin" / "counts"
QUANTITIES = bs.QUANTITIES
KIND = {"M": "mass_matrix", "h": "bias", "g": "gravity", "all J": "jacobians", "combined": "dynamics"}
EVENTS = ("Ir", "I1mr", "D1mr", "D1mw")
TOOLS = ("valgrind", "callgrind_annotate", "nm", "objdump")
# callgrind counts every iteration of a rep-prefixed string instruction as one instruction: glibc's
# memset and memcpy take `rep stosb` / `rep movsb` from a few KB on, and a folded kernel's zeroing of
# its stacked J (6 points nv doubles) would count one instruction per byte. These thresholds keep
# them in their vector loops (one instruction per 32 bytes), whose count is the work done.
TUNABLES = "glibc.cpu.x86_rep_stosb_threshold=0x7fffffffffffffff:glibc.cpu.x86_rep_movsb_threshold=0x7fffffffffffffff"


def loops(exe: Path) -> list[dict]:
    p = subprocess.run([str(exe), "x", "--urdf", "x", "--points", "x", "--list"], capture_output=True, text=True,
                       check=True)
    out = []
    for line in p.stdout.splitlines():
        _, fn, q, side, label = line.split("\t")
        out.append({"fn": fn, "quantity": q, "side": side, "label": label})
    return out


def callgrind(exe: Path, name: str, calls: int, tmp: Path, only: str | None = None) -> tuple[dict, dict, str]:
    """(inclusive, self) counts per function of one run with `calls` calls per loop, and the caches"""
    cg = tmp / f"cg.{name}.{calls}.{only or 'all'}"
    cmd = ["valgrind", "--tool=callgrind", "--cache-sim=yes", f"--callgrind-out-file={cg}", str(exe), name,
           "--urdf", str(bs.model_dir(name) / f"{name}.urdf"), "--points", str(bs.SCALING / f"{name}.points"),
           "--calls", str(calls)] + (["--only", only] if only else [])
    env = dict(os.environ, GLIBC_TUNABLES=":".join(filter(None, [os.environ.get("GLIBC_TUNABLES"), TUNABLES])))
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise SystemExit(f"count_kernels: {' '.join(cmd)} failed:\n{p.stdout}{p.stderr}")
    return _annotate(cg, True), _annotate(cg, False), _cache_config(cg)


def call_graph(exe: Path) -> tuple[dict[str, set[str]], dict[str, int]]:
    """function -> the functions it calls or tail-jumps to, and function -> bytes, of the program"""
    sizes: dict[str, int] = {}
    for line in subprocess.run(["nm", "-S", str(exe)], capture_output=True, text=True, check=True).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tTwW":
            sizes[parts[3]] = max(sizes.get(parts[3], 0), int(parts[1], 16))
    graph: dict[str, set[str]] = {}
    cur = None
    p = subprocess.Popen(["objdump", "-d", "--no-show-raw-insn", str(exe)], stdout=subprocess.PIPE, text=True)
    head = re.compile(r"^[0-9a-f]+ <([^>]+)>:$")
    call = re.compile(r"\s(?:call|jmp)q?\s+[0-9a-f]+ <([^>+]+)>")
    for line in p.stdout:
        m = head.match(line)
        if m:
            cur = m.group(1)
            graph.setdefault(cur, set())
            continue
        if cur and ("call" in line or "jmp" in line):
            m = call.search(line)
            if m and m.group(1) != cur and "@plt" not in m.group(1):
                graph[cur].add(m.group(1))
    p.wait()
    return graph, sizes


def code_bytes(fn: str, graph: dict, sizes: dict) -> int:
    seen, todo = set(), [fn]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo += graph.get(f, ())
    return sum(sizes.get(f, 0) for f in seen)


def per_call(a: dict, b: dict, fn: str, n: int) -> dict:
    """fn's counts per call: (run with 2n calls - run with n) / n, and the first run's own Ir per call"""
    if fn not in a or fn not in b:
        raise SystemExit(f"count_kernels: callgrind has no counts for {fn}")
    d = {ev: (b[fn][ev] - a[fn][ev]) / n for ev in EVENTS}
    d["Ir_first"] = a[fn]["Ir"] / n
    return d


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count-obj", required=True, help="count_pinocchio's object (bench.mk builds it)")
    ap.add_argument("--rt-objs", required=True, help="the runtime's objects, space-separated")
    ap.add_argument("--pin-libs", required=True, help="Pinocchio's link flags")
    ap.add_argument("--robots", default=",".join(bs.ROBOTS), help=f"comma-separated subset of {','.join(bs.ROBOTS)}")
    ap.add_argument("--modes", default="auto,folded", help="comma-separated kernel modes (bench_scaling's)")
    ap.add_argument("--calls", type=int, default=16,
                    help="N: calls per loop in the first run, 2N in the second (a multiple of 16; default 16)")
    ap.add_argument("--phases", action="store_true", help="our loops' functions by instructions (more runs)")
    ap.add_argument("--json", type=Path, default=OUT / "counts.json")
    ap.add_argument("--cxx", default=os.environ.get("CXX", "c++"))
    ap.add_argument("--cc", default=os.environ.get("CC", "cc"))
    args = ap.parse_args(argv)
    if args.calls < 16 or args.calls % 16:
        ap.error(f"argument --calls: a positive multiple of 16, got {args.calls}")
    for tool in TOOLS:
        if shutil.which(tool) is None:
            ap.error(f"{tool} is not installed (the counts need valgrind's callgrind and binutils)")
    robots = [r for r in args.robots.split(",") if r]
    modes = [m for m in args.modes.split(",") if m]
    for r in robots:
        if r not in bs.ROBOTS:
            ap.error(f"unknown robot {r!r} (known: {', '.join(bs.ROBOTS)})")
    for m in modes:
        if m not in bs.MODES:
            ap.error(f"unknown mode {m!r} (known: {', '.join(bs.MODES)})")
    names = [bs.model_name(r, m) for r in robots for m in modes]

    # bench-scaling's cache: generate and compile what changed
    bs.SCALING.mkdir(parents=True, exist_ok=True)
    rec_path = bs.SCALING / "compile.json"
    record = json.loads(rec_path.read_text()) if rec_path.exists() else {}
    objs: list[Path] = []
    for n in names:
        bs.ensure_generated(n)
        bs.write_points(n)
        objs += bs.compile_model(n, args.cc, record)
    rec_path.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    OUT.mkdir(parents=True, exist_ok=True)
    reg = OUT / "registry.o"
    subprocess.run([args.cxx, "-O2", "-std=c++17", f"-I{ROOT / 'runtime'}", "-DBENCH_PIN_REGISTRY",
                    "-DDRM_BENCH_MODELS=" + " ".join(f"X({n})" for n in names),
                    "-c", str(ROOT / "bench" / "bench_pinocchio.cpp"), "-o", str(reg)], check=True)
    exe = ROOT / "bench" / "bin" / "count_pinocchio"
    subprocess.run([args.cxx, "-o", str(exe), args.count_obj, str(reg), *args.rt_objs.split(), *map(str, objs),
                    *args.pin_libs.split()], check=True)
    lp = loops(exe)
    graph, sizes = call_graph(exe)

    n1, n2 = args.calls, 2 * args.calls
    rows: dict[str, dict] = {}
    config = ""
    unstable = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for n in names:
            man = json.loads((bs.model_dir(n) / "manifest.json").read_text())
            a, _, config = callgrind(exe, n, n1, tmp)
            b, _, _ = callgrind(exe, n, n2, tmp)
            kern = {k["kind"]: k["name"] for k in man["kernels"] if k["point"] < 0 or k["kind"] == "jacobians"}
            r = {"nv": man["nv"], "points": len(man["points"]), "code": man.get("kernel_code", "straight"),
                 "quantities": {}}
            for q in QUANTITIES:
                ours_l = next(x for x in lp if x["quantity"] == q and x["side"] == "ours")
                ours = per_call(a, b, ours_l["fn"], n1)
                ours["code_bytes"] = code_bytes(kern[KIND[q]], graph, sizes)
                ways = []
                for x in lp:
                    if x["quantity"] == q and x["side"] == "pin":
                        w = per_call(a, b, x["fn"], n1)
                        w["way"] = x["label"]
                        ways.append(w)
                for c in [ours, *ways]:
                    if abs(c["Ir_first"] - c["Ir"]) > 0.01 * c["Ir"]:
                        unstable.append(f"{n} {q}: {c['Ir_first']:.0f} against {c['Ir']:.0f}")
                pin = min(ways, key=lambda w: w["Ir"])
                r["quantities"][q] = {"ours": ours, "pin": pin, "pin_ways": ways}
            if args.phases:
                r["phases"] = {}
                for q in QUANTITIES:
                    fn = next(x["fn"] for x in lp if x["quantity"] == q and x["side"] == "ours")
                    _, sa, _ = callgrind(exe, n, n1, tmp, only=fn)
                    _, sb, _ = callgrind(exe, n, n2, tmp, only=fn)
                    tot = r["quantities"][q]["ours"]["Ir"]
                    parts = sorted(((f, (sb[f]["Ir"] - sa.get(f, {}).get("Ir", 0)) / n1) for f in sb if f != "PROGRAM"),
                                   key=lambda t: -t[1])
                    r["phases"][q] = [(f, ir) for f, ir in parts if ir >= 0.02 * tot][:8]
            rows[n] = r
    lines = [f"count_kernels: per call, (counts of {n2} calls - counts of {n1}) / {n1}, callgrind's inclusive counts "
             f"of each loop's function; ours = the kernel through the table's pointer (codegen's mode: auto, or "
             f"folded = `--kernels folded`), Pin. = Pinocchio's way with the fewest instructions; "
             f"D1 misses = reads + writes; code = ours' machine code reachable from the kernel. Simulated caches: "
             f"{config}", "",
             "| model | nv | kernels | quantity | Ir ours | Ir Pin. | Ir ratio | I1 miss ours | I1 miss Pin. | "
             "D1 miss ours | D1 miss Pin. | code KB ours | Pinocchio's way |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for n, r in rows.items():
        for q in QUANTITIES:
            o, p = r["quantities"][q]["ours"], r["quantities"][q]["pin"]
            lines.append(f"| {n} | {r['nv']} | {r['code']} | {q} | {o['Ir']:.0f} | {p['Ir']:.0f} | "
                         f"{o['Ir'] / p['Ir']:.2f} | {o['I1mr']:.1f} | {p['I1mr']:.1f} | "
                         f"{o['D1mr'] + o['D1mw']:.1f} | {p['D1mr'] + p['D1mw']:.1f} | {o['code_bytes'] / 1024:.1f} | "
                         f"{p['way']} |")
    print("\n".join(lines) + "\n")
    if args.phases:
        print("  our loops' functions by instructions per call (self counts, at least 2 % of the loop's)")
        for n, r in rows.items():
            for q, parts in r["phases"].items():
                tot = r["quantities"][q]["ours"]["Ir"]
                print(f"  {n:<18} {q:<9} " + "; ".join(f"{f} {ir:.0f} ({ir / tot:.0%})" for f, ir in parts))
        print()
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"calls": [n1, n2], "caches": config, "models": rows}, indent=1) + "\n")
    if unstable:
        print("count_kernels: instructions per call not stable between the two runs (more than 1 %):\n  " +
              "\n  ".join(unstable), file=sys.stderr)
        return 1
    print(f"  per call: every loop's instructions in the run of {n1} calls are within 1 % of the {n1} more of "
          f"the run of {n2}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

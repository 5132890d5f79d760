"""Where a model's kernels spend their time, counted rather than timed: instructions, simulated
cache misses, code size and arithmetic per call of every kernel, from valgrind's callgrind.

    .venv/bin/python -m bench.profile_kernels [--model NAME | --dir DIR] [--calls N] [--opt=-O2] [--out FILE]

``--model`` is a built-in model (generated/NAME), ``--dir`` a folder written by
``python -m codegen --urdf FILE --out DIR``. bench/profile_kernels.c is compiled with the model's
C at ``--opt`` and run once under ``valgrind --tool=callgrind --cache-sim=yes``, calling every
kernel N times; callgrind_annotate's inclusive counts of each kernel's function over N are one
call's (set-up excluded). Counts do not depend on the load of a shared machine, which timings do
(bench_kernels times the same calls).

Columns: Ir (instructions, and of those the ones in the functions the kernel calls: libm's sincos
almost only),
I1 and D1 misses (callgrind's simulation of this machine's L1 caches, printed in the table's
heading), D refs (loads + stores), the kernel's machine code (bytes of its exported function and
of its CasADi body unless inlined, ``nm -S``), and its arithmetic in the C source: the operators and math calls of the body
(+ - * / and sin, cos, sqrt, ...), the count of what CasADi emitted. A kernel called over and
over in a loop keeps its code in I1 if it fits; the ratio of code bytes to the I1 size says how
far each kernel is from that.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EVENTS = ("Ir", "Dr", "Dw", "I1mr", "D1mr", "D1mw")
OPS = re.compile(r"(?<![eE])[-+*/](?!=)|\b(?:sin|cos|tan|sqrt|exp|log|pow|atan2|fabs|tanh|asin|acos|atan)\(")


def _annotate(out: Path, inclusive: bool) -> dict[str, dict[str, int]]:
    """callgrind_annotate's per-function counts: function -> event -> count."""
    res = subprocess.run(["callgrind_annotate", f"--inclusive={'yes' if inclusive else 'no'}", "--threshold=100",
                          "--show=" + ",".join(EVENTS), str(out)], capture_output=True, text=True, check=True)
    table = {}
    for line in res.stdout.splitlines():
        m = re.match(r"^\s*((?:[\d,.]+(?: \([ \d.]+%\))?\s+){" + str(len(EVENTS)) + r"})(\S+:)?(\S+)", line)
        if not m:
            continue
        nums = re.findall(r"([\d,]+|\.)(?: \([ \d.]+%\))?\s+", m.group(1))
        vals = [0 if v == "." else int(v.replace(",", "")) for v in nums[:len(EVENTS)]]
        table[m.group(3)] = dict(zip(EVENTS, vals))
    return table


def _cache_config(out: Path) -> str:
    res = subprocess.run(["callgrind_annotate", str(out)], capture_output=True, text=True, check=True)
    return "; ".join(ln.strip() for ln in res.stdout.splitlines() if re.match(r"^(I1|D1) cache:", ln))


def _bodies(c_file: Path) -> dict[str, str]:
    """Exported kernel name -> the name of the CasADi function it calls."""
    text = c_file.read_text()
    out = {}
    for m in re.finditer(r"CASADI_SYMBOL_EXPORT int (\w+)\(const casadi_real\*\* arg[^{]*\{\s*return (casadi_f\d+)\(", text):
        out[m.group(1)] = m.group(2)
    return out


def _symbol(name: str, body: str, table: dict) -> list[str]:
    """The symbols a kernel's code is under: its exported wrapper, and its CasADi body unless
    the compiler inlined that (CASADI_PREFIX makes casadi_fN <model>_fN, perhaps .constprop.K)."""
    model_prefix = name.rsplit("_", 1)[0]
    out = [name]
    n = body[len("casadi_"):]
    for sym in table:
        if re.fullmatch(rf"\w+_{n}(\.[a-z]+\.\d+)*", sym) and sym.startswith(model_prefix.split("_")[0]):
            out.append(sym)
    return out


def _ops(c_file: Path) -> dict[str, int]:
    """casadi_fN -> operators and math calls in its body."""
    text = c_file.read_text()
    out = {}
    for m in re.finditer(r"^static int (casadi_f\d+)\(const casadi_real\*\* arg.*?\n\}\n", text, re.S | re.M):
        body = "\n".join(ln for ln in m.group(0).splitlines() if "=" in ln and not ln.lstrip().startswith(("casadi_real", "static", "if", "for")))
        body = re.sub(r"\b\d+(\.\d*)?([eE][-+]?\d+)?", "0", body)  # numbers' signs and exponents are not arithmetic
        out[m.group(1)] = sum(len(OPS.findall(ln.split("=", 1)[1])) for ln in body.splitlines())
    return out


def _sizes(obj: Path) -> dict[str, int]:
    res = subprocess.run(["nm", "-S", "--size-sort", str(obj)], capture_output=True, text=True, check=True)
    out = {}
    for line in res.stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tT":
            out[parts[3]] = int(parts[1], 16)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.profile_kernels", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--model", default="humanoid_r_toe", help="built-in model under generated/ (default humanoid_r_toe)")
    g.add_argument("--dir", type=Path, help="a folder written by python -m codegen --urdf FILE --out DIR")
    ap.add_argument("--calls", type=int, default=50, help="calls per measurement (default 50)")
    ap.add_argument("--opt", default="-O2", choices=("-O0", "-O1", "-O2", "-O3", "-Os"))
    ap.add_argument("--out", type=Path, help="markdown file to write the table to")
    args = ap.parse_args(argv)
    if args.calls < 1:
        ap.error(f"argument --calls: must be >= 1, got {args.calls}")
    for tool in ("valgrind", "callgrind_annotate", "nm", os.environ.get("CC", "cc")):
        if shutil.which(tool) is None:
            ap.error(f"{tool} is not installed (the profile needs valgrind's cachegrind, binutils' nm and a C compiler)")
    folder = args.dir if args.dir else ROOT / "generated" / args.model
    if not (folder / "manifest.json").is_file():
        ap.error(f"argument {'--dir' if args.dir else '--model'}: no manifest.json in {folder}")
    man = json.loads((folder / "manifest.json").read_text())
    name = man["model"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cc = os.environ.get("CC", "cc")
        flags = ["-std=c99", args.opt, "-Wno-unused-parameter", f"-I{ROOT / 'runtime'}", f"-I{folder}"]
        obj = tmp / "kernels.o"
        subprocess.run([cc, *flags, "-c", str(folder / f"{name}.c"), "-o", str(obj)], check=True)
        binary = tmp / "profile"
        subprocess.run([cc, *flags, f"-DDRM_PROFILE_MODEL={name}", str(ROOT / "bench" / "profile_kernels.c"),
                        str(obj), str(folder / f"{name}_model.c"), *map(str, sorted((ROOT / "runtime").glob("*.c"))),
                        "-lm", "-o", str(binary)], check=True)
        bodies, ops = _bodies(folder / f"{name}.c"), _ops(folder / f"{name}.c")
        sizes = _sizes(binary)
        cg = tmp / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", "--cache-sim=yes", f"--callgrind-out-file={cg}",
                        str(binary), "all", str(args.calls), "direct"], capture_output=True, check=True)
        incl, self_ = _annotate(cg, True), _annotate(cg, False)
        config = _cache_config(cg)
        rows = []
        for kern in man["kernels"]:
            kname = kern["name"]
            body = bodies.get(kname, "")
            syms = _symbol(kname, body, sizes) if body else [kname]
            if kname not in incl:
                raise SystemExit(f"profile_kernels: callgrind has no counts for {kname}")
            row = {"kernel": kname, "kind": kern["kind"]}
            for ev in EVENTS:
                row[ev] = incl[kname][ev] / args.calls
            row["self"] = sum(self_.get(sy, {}).get("Ir", 0) for sy in syms) / args.calls
            row["code"] = sum(sizes.get(sy, 0) for sy in syms)
            row["ops"] = ops.get(body, 0)
            rows.append(row)
    lines = [f"`python -m bench.profile_kernels {'--dir ' + str(args.dir) if args.dir else '--model ' + args.model}"
             f" --calls {args.calls} --opt={args.opt}`: {name}, nv {man['nv']}, {len(man['points'])} points; "
             f"counts per call; the simulated caches: {config}", "",
             "| kernel | Ir | of which in callees (libm's sincos) | I1 misses | D refs | D1 misses | code bytes | ops in the C | own Ir / op |",
             "|---|---|---|---|---|---|---|---|---|"]
    per_point = {}
    for r in rows:
        if r["kind"] in ("jacobian", "jacobian_dot_qdot"):
            per_point.setdefault(r["kind"], []).append(r)
            continue
        lines.append(_line(r))
    for kind, rs in per_point.items():  # one line per kind: the per-point kernels summed
        tot = {key: sum(r[key] for r in rs) for key in rs[0] if key not in ("kernel", "kind")}
        lines.append(_line({"kernel": f"all {len(rs)} `{kind}` kernels, summed", **tot}))
    table = "\n".join(lines) + "\n"
    print(table)
    if args.out:
        args.out.write_text(table)
    return 0


def _line(r: dict) -> str:
    return (f"| {r['kernel']} | {r['Ir']:.0f} | {r['Ir'] - r['self']:.0f} | {r['I1mr']:.0f} | {r['Dr'] + r['Dw']:.0f} | "
            f"{r['D1mr'] + r['D1mw']:.0f} | {r['code']} | {r['ops']} | "
            f"{r['self'] / r['ops'] if r['ops'] else float('nan'):.2f} |")


if __name__ == "__main__":
    raise SystemExit(main())

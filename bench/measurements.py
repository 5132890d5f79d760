"""docs/measurements.md from the benchmarks' result files: each bench target records its run in
build/bench/<target>.json, and one small step assembles the page from those files alone.

    python -m bench.measurements record TARGET [--knob NAME=VALUE]... [--cc CC] [--cxx CXX]
        [--skip REASON] [--note TEXT]... [--data FILE]... [--results DIR] -- 'COMMAND' ['COMMAND' ...]
    python -m bench.measurements page [--results DIR] [--out docs/measurements.md] [--targets T ...]
        [--run-id ID]
    python -m bench.measurements targets

``record`` (bench/bench.mk calls it for every bench target) runs each COMMAND in turn with
``sh -c`` from the repository's root, passes its output through to the terminal as it comes, and
writes DIR/TARGET.json (default build/bench/): the commands with their standard output, the
markdown tables in it (as header and rows), their status and time; the make command that
reproduces the run (TARGET and the knobs set on the command line or in the environment, as
``--knob``); the date, the load average at its start and end, the commit and whether the tree
had uncommitted changes, the machine, the compilers and the Python packages that matter; and the
JSON files a benchmark wrote itself (``--data``, when this run wrote them). It stops at the first
command that fails, records the run as failed and exits with that command's status.
``--skip REASON`` records a benchmark that cannot run here (a missing peer or tool); a run whose
every command printed only ``<name>: skipped: <reason>`` is recorded as skipped too. ``--note``
adds a sentence to the section.

``page`` writes the page: a header (date, machine, commit, versions), then one section per
benchmark, in ``make bench``'s order (``targets`` prints it): its make command, what it compares
against which peer, its date and load, and its output, tables as tables. The page is replaced
only when it is complete: a benchmark without a result file, a failed one, or (with ``--run-id``)
one recorded by another run makes ``page`` refuse, exit 1 and leave the existing page as it was;
the new page is written to a temporary file beside it and renamed over it.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import re
import shlex
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "build" / "bench"
PAGE = "docs/measurements.md"

# make bench's benchmarks, in its order: target -> what it compares, ours against which peer
BENCHES = {
    "bench-humanoid": "The paper humanoid's generated kernels (M, h, g, every point's J, the combined call) "
                      "against Pinocchio's C++ API on the same URDF: checked equal first, then timed "
                      "interleaved in one process.",
    "bench-scaling": "ns per call against nv of M, h, g, all J and the combined call, ours (codegen's default "
                     "kernels, and each other mode asked for: the folded ones by default) against Pinocchio's "
                     "C++ API, interleaved in one process per robot and mode, on robots of 2 to 101 coordinates.",
    "bench-counts": "Instructions and simulated I1 and D1 misses per call of M, h, g, all J and the combined "
                    "call, ours against Pinocchio's C++ API (its way with the fewest instructions), counted under "
                    "valgrind's callgrind on bench-scaling's robots: counts, not timings.",
    "bench-tree": "runtime/tree.c's looped CRBA and RNEA, and the hybrid (straight-line bodies, looped "
                  "recursion), against the straight-line kernels and Pinocchio's C++ API, interleaved in "
                  "one process per robot.",
    "bench-kernels": "ns per call of every generated kernel through the runtime's checked call "
                     "(drm_kernel_eval) against the CasADi function called directly, and the runtime's "
                     "measures at the model's sizes.",
    "bench-profile": "Instructions, simulated cache misses, code size and arithmetic per call of every kernel, "
                     "counted under valgrind's callgrind: counts, not timings, and no peer.",
    "bench-sweep": "The 4-link arm's reconfiguration maps from the C sweep against a vectorised numpy peer "
                   "computing the same measures on the same grid, checked equal first, interleaved.",
    "bench-map": "The 4-link arm's reconfiguration map as one C loop alone, without Python or numpy: the C "
                 "side of bench-sweep (no peer).",
    "bench-walker": "One 1 ms time step with contacts against MuJoCo's mj_step on the same URDF from the same "
                    "state, interleaved; and the walker's own speed (control period, real-time factor, the "
                    "three-gain study).",
    "bench-python": "The Python API per call, single and batched, against Pinocchio's Python bindings and the "
                    "bare C loop, at the paper humanoid's sizes, checked equal first, interleaved.",
    "bench-gradient": "The exact DRMM gradient (reverse and forward methods) against central differences of "
                      "the measure, interleaved.",
    "bench-load": "Model construction from a URDF: Model.from_urdf against pinocchio.buildModelFromUrdf + "
                  "createData on example-robot-data's URDFs, interleaved in one process.",
    "bench-cluster": "The chunked study runner on 0, 1 and 2 local Dask workers against the study's own "
                     "in-process loop, timed alternately: throughput and per-chunk overhead.",
}
VERSIONS = (("Python", None), ("numpy", "numpy"), ("cffi", "cffi"), ("Pinocchio (pin)", "pin"),
            ("MuJoCo", "mujoco"), ("CasADi", "casadi"), ("example-robot-data", "example-robot-data"))
SKIP = re.compile(r"^\s*[\w.-]+: skipped: (.+?)\s*$")
QUICK = "BENCH_QUICK"


class PageError(RuntimeError):
    """The page cannot be written complete: what is missing or failed."""


# ---- what a run records ---------------------------------------------------------------------------
def _utc(t: float) -> str:
    return _dt.datetime.fromtimestamp(t, _dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def _load() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def _git(*args: str) -> str:
    try:
        p = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return p.stdout.rstrip("\n") if p.returncode == 0 else ""


def commit() -> dict:
    """HEAD (short), and the paths that differ from it: the page itself does not count, writing it
    is what the run is for."""
    changed = [ln[3:] for ln in _git("status", "--porcelain").splitlines() if ln[3:] != PAGE]
    return {"commit": _git("rev-parse", "--short", "HEAD").strip() or "unknown", "dirty": bool(changed),
            "changed": changed}


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    mem = None
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
        for ln in Path("/proc/meminfo").read_text().splitlines():
            if ln.startswith("MemTotal:"):
                mem = f"{int(ln.split()[1]) / 2**20:.1f} GiB"
                break
    except OSError:
        pass
    try:
        distro = platform.freedesktop_os_release().get("PRETTY_NAME")
    except (OSError, AttributeError):
        distro = None
    system = f"{platform.system()} {platform.release()} {platform.machine()}"
    return {"cpu": cpu, "cores": os.cpu_count(), "memory": mem,
            "os": f"{distro} ({system})" if distro else system}


def _first_line(cmd: list[str]) -> str | None:
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return None
    out = (p.stdout or p.stderr).strip().splitlines()
    return out[0].strip() if p.returncode == 0 and out else None


def versions(cc: str, cxx: str) -> dict:
    from importlib import metadata

    out = {}
    out["C compiler"] = _first_line([*shlex.split(cc), "--version"]) if cc else None
    out["C++ compiler"] = _first_line([*shlex.split(cxx), "--version"]) if cxx else None
    for label, dist in VERSIONS:
        if dist is None:
            out[label] = f"{platform.python_implementation()} {platform.python_version()}"
            continue
        try:
            out[label] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[label] = None
    out["valgrind"] = _first_line(["valgrind", "--version"])
    return out


def tables(text: str) -> list[dict]:
    """The markdown tables in a command's output: [{"header": [...], "rows": [[...], ...]}]."""
    out, block = [], []
    for line in [*text.splitlines(), ""]:
        s = line.strip()
        if s.startswith("|"):
            block.append([c.strip() for c in s.strip("|").split("|")])
            continue
        if len(block) >= 2 and all(re.fullmatch(r":?-+:?", c) for c in block[1] if c):
            out.append({"header": block[0], "rows": block[2:]})
        block = []
    return out


def _pump(src, sink, keep: list[str]) -> None:
    for line in iter(src.readline, ""):
        sink.write(line)
        sink.flush()
        keep.append(line)
    src.close()


def run(cmd: str) -> dict:
    """Run one shell command from the root, its output passed through and kept."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    t0 = time.monotonic()
    p = subprocess.Popen(["sh", "-c", cmd], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, bufsize=1)
    out: list[str] = []
    err: list[str] = []
    pumps = [threading.Thread(target=_pump, args=(p.stdout, sys.stdout, out)),
             threading.Thread(target=_pump, args=(p.stderr, sys.stderr, err))]
    for t in pumps:
        t.start()
    rc = p.wait()
    for t in pumps:
        t.join()
    stdout = "".join(out)
    return {"command": cmd, "status": rc, "seconds": round(time.monotonic() - t0, 1),
            "stdout": stdout, "stderr": "".join(err), "tables": tables(stdout)}


def _write_json(path: Path, obj) -> None:
    """``obj`` to ``path`` through a temporary file beside it: a reader never sees half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(obj, indent=1) + "\n")
    tmp.replace(path)


def record(a: argparse.Namespace) -> int:
    knobs = []
    for k in a.knob:
        name, sep, value = k.partition("=")
        if not sep:
            raise SystemExit(f"measurements: --knob {k!r}: expected NAME=VALUE")
        knobs.append([name, value])
    t_start = time.time()
    res = {"target": a.target, "knobs": knobs, "run_id": os.environ.get("BENCH_RUN_ID") or None,
           "started": _utc(t_start), "load_start": _load(), **commit(), "machine": machine(),
           "versions": versions(a.cc, a.cxx), "notes": list(a.note), "commands": [], "data": {}}
    t0 = time.monotonic()
    rc = 0
    if a.skip:
        res["status"], res["reason"] = "skipped", a.skip
    else:
        for cmd in a.commands:
            c = run(cmd)
            res["commands"].append(c)
            if c["status"] != 0:
                rc = c["status"]
                break
        skips = [m.group(1) for c in res["commands"] for m in map(SKIP.match, c["stdout"].splitlines()) if m]
        if rc:
            res["status"] = "failed"
        elif res["commands"] and len(skips) == len(res["commands"]) and all(
                len(c["stdout"].strip().splitlines()) == 1 for c in res["commands"]):
            res["status"], res["reason"] = "skipped", "; ".join(skips)
        else:
            res["status"] = "ok"
        for f in a.data:  # a file left by an earlier run is not this run's
            p = Path(f) if Path(f).is_absolute() else ROOT / f
            if p.is_file() and p.stat().st_mtime >= t_start - 1:
                try:
                    res["data"][_rel(str(p))] = json.loads(p.read_text())
                except ValueError:
                    pass
    res["seconds"] = round(time.monotonic() - t0, 1)
    res["finished"] = _utc(time.time())
    res["load_end"] = _load()
    _write_json(a.results / f"{a.target}.json", res)
    return rc


# ---- the page -------------------------------------------------------------------------------------
def _rel(text: str) -> str:
    """Paths inside the checkout, shown relative to it (the page does not depend on where it ran)."""
    return text.replace(str(ROOT) + "/", "").replace(str(ROOT), ".")


def make_command(res: dict) -> str:
    return " ".join(["make", res["target"], *(f"{k}={shlex.quote(v)}" for k, v in res["knobs"])])


def _fence(lines: list[str]) -> list[str]:
    ticks = "```"
    while any(ticks in ln for ln in lines):
        ticks += "`"
    return [ticks, *lines, ticks, ""]


def render_output(cmd: str, stdout: str) -> list[str]:
    """A command's output as a transcript: text in fenced blocks (the command first), markdown
    table rows (lines starting with "|") as tables."""
    out: list[str] = []
    text = [f"$ {_rel(cmd)}"]
    rows: list[str] = []
    for line in _rel(stdout).splitlines():
        line = line.rstrip()
        if line.lstrip().startswith("|"):
            while text and not text[-1].strip():
                text.pop()
            if text:
                out += _fence(text)
            text = []
            rows.append(line.strip())
            continue
        if rows:
            out += rows + [""]
            rows = []
        if line or text:
            text.append(line)
    if rows:
        out += rows + [""]
    while text and not text[-1].strip():
        text.pop()
    if text:
        out += _fence(text)
    return out


def _loadavg(v: list[float]) -> str:
    return " / ".join(f"{x:.2f}" for x in v) if v else "unknown"


def _commit_text(res: dict) -> str:
    c = f"`{res['commit']}`"
    if res["changed"]:
        shown = ", ".join(res["changed"][:8]) + (", ..." if len(res["changed"]) > 8 else "")
        return c + f", with uncommitted changes ({shown})"
    return c + ", clean tree"


def _machine_text(m: dict) -> str:
    return f"{m['cpu']}, {m['cores']} cores, {m['memory'] or 'memory unknown'}"


def _same(results: list[dict], key) -> bool:
    vals = {json.dumps(key(r), sort_keys=True) for r in results}
    return len(vals) == 1


def _quick(res: dict) -> bool:
    return any(k == QUICK and v not in ("", "0") for k, v in res["knobs"])


def load_results(results_dir: Path, targets: list[str], run_id: str | None = None) -> dict:
    """target -> its result; PageError naming every target that has no usable result."""
    found, problems = {}, []
    for t in targets:
        f = results_dir / f"{t}.json"
        if not f.is_file():
            problems.append(f"{t}: no result file ({_rel(str(f))}): not run")
            continue
        try:
            res = json.loads(f.read_text())
        except ValueError as exc:
            problems.append(f"{t}: {_rel(str(f))} is not JSON ({exc})")
            continue
        if res.get("target") != t:
            problems.append(f"{t}: {_rel(str(f))} records {res.get('target')!r}")
        elif res.get("status") not in ("ok", "skipped"):
            problems.append(f"{t}: {res.get('status', 'no status')} (make {t} again)")
        elif run_id is not None and res.get("run_id") != run_id:
            problems.append(f"{t}: recorded by another run ({res.get('run_id')}, not {run_id})")
        else:
            found[t] = res
    if problems:
        raise PageError("; ".join(problems))
    return found


def section(target: str, res: dict, show: dict) -> list[str]:
    out = [f"## `{make_command(res)}`", "", f"**Compares:** {BENCHES.get(target, '(no description)')}", ""]
    when = (f"Ran {res['started']} for {res['seconds']:.0f} s; load average (1 / 5 / 15 min) "
            f"{_loadavg(res['load_start'])} at its start, {_loadavg(res['load_end'])} at its end.")
    if show["commit"]:
        when += f" Commit {_commit_text(res)}."
    out += [when, ""]
    if show["machine"]:
        out += [f"Machine: {_machine_text(res['machine'])}; {res['machine']['os']}.", ""]
    if show["versions"]:
        out += ["Versions: " + "; ".join(f"{k} {v or 'not installed'}" for k, v in res["versions"].items()) + ".", ""]
    for note in res["notes"]:
        out += [f"Note: {note}.", ""]
    if res["status"] == "skipped":
        return out + [f"**Skipped**: {_rel(res['reason'])}.", ""]
    for c in res["commands"]:
        out += render_output(c["command"], c["stdout"])
    return out


def page(results_dir: Path, targets: list[str] | None = None, run_id: str | None = None,
         now: float | None = None) -> str:
    """The page's text; PageError when a benchmark's result is missing or failed."""
    targets = list(BENCHES) if targets is None else list(targets)
    if not targets:
        raise PageError("no benchmarks named")
    found = load_results(results_dir, targets, run_id)
    rs = [found[t] for t in targets]
    first = rs[0]
    same = {"commit": _same(rs, lambda r: [r["commit"], r["changed"]]),
            "machine": _same(rs, lambda r: r["machine"]), "versions": _same(rs, lambda r: r["versions"])}
    ids = {r["run_id"] for r in rs}
    lines = ["# Measurements", "",
             "Every figure on this page was printed by a benchmark of `make bench` and copied here by "
             "bench/measurements.py from its result file (build/bench/<target>.json); none is written by hand. "
             "bench/README.md says what each benchmark times, against which peer, and how. Each ratio is "
             "against a peer timed in the same run, interleaved with ours.", ""]
    if any(_quick(r) for r in rs):
        quick = [f"`{r['target']}`" for r in rs if _quick(r)]
        lines += [f"**Quick run ({QUICK}=1: a few short repeats, to check the plumbing): these figures are not "
                  "measurements.** " + ("Every section." if len(quick) == len(rs) else "Sections " + ", ".join(quick) + "."),
                  ""]
    if len(ids) != 1 or None in ids:
        lines += ["The sections were recorded by separate runs (a benchmark rerun on its own, then `make bench-page`): "
                  "each gives its own date.", ""]
    started, finished = min(r["started"] for r in rs), max(r["finished"] for r in rs)
    header = [("page written", _utc(time.time() if now is None else now)),
              ("benchmarks ran", f"{started} to {finished}"),
              ("machine", _machine_text(first["machine"]) if same["machine"] else "differs: see each section"),
              ("OS", first["machine"]["os"] if same["machine"] else "differs: see each section"),
              ("commit", _commit_text(first) if same["commit"] else "differs: see each section")]
    if same["versions"]:
        header += [(k, v or "not installed") for k, v in first["versions"].items()]
    else:
        header.append(("versions", "differ: see each section"))
    lines += ["| | |", "|---|---|", *(f"| {k} | {v} |" for k, v in header), ""]
    skipped = [r for r in rs if r["status"] == "skipped"]
    if skipped:
        lines += ["Skipped here (the reason in the section): " + ", ".join(f"`{r['target']}`" for r in skipped)
                  + ".", ""]
    if any(r["knobs"] and not (len(r["knobs"]) == 1 and _quick(r)) for r in rs):
        lines += ["Some benchmarks ran with knobs set (their headings give them): their repeats or sizes may not "
                  "be the defaults.", ""]
    lines += ["Sections: " + ", ".join(f"`{t}`" for t in targets) + ".", ""]
    show = {k: not v for k, v in same.items()}
    for t in targets:
        lines += section(t, found[t], show)
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines) + "\n"


def write_page(out: Path, text: str) -> None:
    """``text`` to ``out`` through a temporary file beside it, renamed over the page: the page is
    the old one or the new one, never half of one."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text)
        tmp.replace(out)
    finally:
        if tmp.exists():
            tmp.unlink()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.measurements", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("record", help="run a benchmark's commands and write its result file")
    r.add_argument("target", help="the bench target, e.g. bench-load")
    r.add_argument("--knob", action="append", default=[], help="NAME=VALUE, a knob the make command set")
    r.add_argument("--cc", default=os.environ.get("CC", "cc"))
    r.add_argument("--cxx", default=os.environ.get("CXX", "c++"))
    r.add_argument("--skip", default=None, help="record the benchmark as skipped, with this reason")
    r.add_argument("--note", action="append", default=[], help="a sentence for the section")
    r.add_argument("--data", action="append", default=[], help="a JSON file the commands write, kept in the result")
    r.add_argument("--results", type=Path, default=RESULTS)
    r.add_argument("commands", nargs="*", help="after --: shell commands, run in turn from the repository's root")
    p = sub.add_parser("page", help="write the page from the result files (refused unless complete)")
    p.add_argument("--results", type=Path, default=RESULTS)
    p.add_argument("--out", type=Path, default=ROOT / PAGE)
    p.add_argument("--targets", nargs="+", default=None, help=f"the sections (default: {' '.join(BENCHES)})")
    p.add_argument("--run-id", default=None, help="refuse results recorded by another run than this one")
    sub.add_parser("targets", help="print make bench's benchmarks, in its order")
    argv = list(sys.argv[1:] if argv is None else argv)
    # the commands follow "--" (argparse would give the positional list nothing once TARGET is seen)
    commands = argv[argv.index("--") + 1:] if "--" in argv else []
    a = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    if a.what == "record":
        a.commands = [*a.commands, *commands]
    if a.what == "targets":
        print(" ".join(BENCHES))
        return 0
    if a.what == "record":
        if not a.skip and not a.commands:
            ap.error("record: give the commands to run, or --skip REASON")
        return record(a)
    try:
        text = page(a.results, a.targets, a.run_id or None)
    except PageError as exc:
        print(f"measurements: {_rel(str(a.out))} not written (left as it was): {exc}", file=sys.stderr)
        return 1
    write_page(a.out, text)
    print(f"measurements: wrote {_rel(str(a.out.resolve()))} from {_rel(str(a.results.resolve()))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

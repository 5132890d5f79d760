"""The studies cut into chunks, run by bindings.runner.cluster and kept in a bindings.runner.store folder.

By default every study whose work is more than one chunk runs this way on a local Dask cluster
of N processes, N = the cores (``--workers N`` to choose, ``--workers 0`` serially in this
process, ``--scheduler URL`` on an existing cluster); a study whose work is one chunk runs
in-process, unchunked, as before, saying so on stderr (mode(): a cluster's start costs more than
one chunk, and one chunk cannot use a second worker). Any chunking option (``--workers``,
``--scheduler``, ``--resume``, ``--chunk``, the walking study's ``--grid``) makes every named
study run chunked. What is chunked:

- manipulator: the (q2, q4) grid in row-major order, ``--chunk`` postures a chunk (default
  MANIPULATOR_CHUNK); grid.csv, summary.json and the figures as the in-process study writes them;
- walking ``--grid "NAME=LO:HI:STEP,NAME=A|B|C,..."``: one walk (bindings.gait.run) per cell of
  the product of the values, ``--chunk`` cells a chunk (default 1); grid.csv, grid.parquet,
  summary.json, grid.png;
- robot ``--samples N``: the postures of the in-process study (the same random stream: each
  chunk advances the generator to its first posture), ``--chunk`` postures a chunk; the same
  outputs. The model folder reaches the workers as its generated sources (the manifest and the two
  C files and headers), keyed by their SHA-256; each worker writes them once under its cache
  (bindings.core.folder.cache_dir()/shipped/<sha>) and compiles them there once (bindings.core.folder's
  content-keyed library cache), so workers need a C compiler but not the folder;
- humanoid: its measures (bindings.sweep.humanoid.study_items: every posture in each contact
  variant, then the crouch series) in their order, ``--chunk`` measures a chunk (default
  HUMANOID_CHUNK); the summary and figures as the in-process study writes them, drawn at the end.
"""
from __future__ import annotations

import argparse
import functools
import hashlib
import itertools
import math
import os
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..cli import options, output
from ..runner import cluster
from ..runner import store as _store
from .common import with_defaults

# postures a chunk, chosen by bench/bench_cluster.py (bench/README.md): a chunk costs ~10 ms on the
# client (transfer, Parquet, manifest) whatever its size, so it should compute for >= 0.2 s to keep
# that < 5 %: UR5's 65536 postures take ~0.4 s; the manipulator's (0.7 us a posture) only ~50 ms
# and its rows cost about as much to move and write as to compute: it is bound by its data
MANIPULATOR_CHUNK = 65536
ROBOT_CHUNK = 65536
# measures a chunk (a posture of the humanoid in one contact variant, ~0.3 ms): 1024 is ~0.3 s of
# compute, 3 % overhead on one worker (a chunk's floor is 5-10 ms), 512 was 7 % (bench/README.md)
HUMANOID_CHUNK = 1024
WALKING_CHUNK = 1          # cells a chunk: one walk is 0.2 s (4 steps) .. minutes, above 20 x the overhead
MAX_CHUNKS = 100_000
MAX_CELLS = 1_000_000
CHUNKED = ("manipulator", "humanoid", "walking", "robot")
UNITS = {"manipulator": "postures", "humanoid": "measures", "walking": "walks", "robot": "postures"}
# what a local Dask cluster adds to a one-chunk study on this 2-core machine: the default
# manipulator 1.3 s -> 3.1 s, the default humanoid 4.2 s -> 7.5 s with --workers 2 (bench/README.md)
CLUSTER_START_S = 2
# the options that make a study run chunked, as their attributes and flags
ENGAGE = (("workers", "--workers"), ("scheduler", "--scheduler"), ("resume", "--resume"), ("chunk", "--chunk"),
          ("grid", "--grid"))


def add_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("chunked runs on a Dask cluster (manipulator, walking --grid, robot --samples)")
    g.add_argument("--workers", type=options.integer(0, 1024), default=None, metavar="N",
                   help="a local Dask cluster of N worker processes (default: the cores; a study whose work "
                        "is one chunk then runs in this process, unchunked, saying so); 0: the chunks run "
                        "serially in this process")
    g.add_argument("--scheduler", type=scheduler_address, default=None, metavar="tcp://HOST:PORT",
                   help="an existing dask.distributed scheduler (dask scheduler; dask worker tcp://HOST:PORT)")
    g.add_argument("--resume", action="store_true",
                   help="resume the store in DIR/<study> (a client killed mid-run): refused unless it holds "
                        "a run of the same inputs and code")
    g.add_argument("--chunk", type=options.integer(1, 10_000_000), default=None, metavar="N",
                   help=f"postures (manipulator, robot; default {MANIPULATOR_CHUNK}) or walking cells "
                        f"(default {WALKING_CHUNK}) a chunk")
    g.add_argument("--grid", default=None, metavar="SPEC",
                   help="walking: a grid over walker parameters instead of the gain comparison, e.g. "
                        "\"gain=800:1200:50,swap_rule=flat|strike\" (LO:HI:STEP includes HI; A|B|C a list)")


def scheduler_address(text: str) -> str:
    if not re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(:\d{1,5})?/?", text):
        raise argparse.ArgumentTypeError(f"expected a scheduler address like tcp://HOST:PORT, got {text!r}")
    return text


def engaged(args) -> list[str]:
    """The chunking options given (empty: the studies run in-process as before)."""
    out = []
    for name, flag in ENGAGE:
        v = getattr(args, name, None)
        if v is not None and v is not False:
            out.append(flag)
    return out


def mode(name: str, args) -> tuple[bool, str | None]:
    """(whether the study ``name`` runs chunked, a note saying why not). With a chunking option
    every named study runs chunked (validate() refused those that cannot). Without one (the
    default: a local cluster of the cores) a study runs chunked when its work is more than one
    chunk; one chunk cannot use a second worker, and starting the cluster costs more than the
    chunk (CLUSTER_START_S, bench/README.md): that study runs in this process, unchunked (the same
    numbers and files, bindings.sweep.<study>.run), and the note says so."""
    if engaged(args):
        return True, None
    if name == "walking":
        return False, ("the gain comparison runs in this process (a walk at each of the gains, unchunked); "
                       "a grid of walks runs chunked: --grid \"gain=800:1200:50,...\"")
    if name == "robot" and getattr(args, "samples", None) is None:
        return False, "one posture (no --samples): runs in this process, unchunked"
    plan = PLANS[name](args)
    if len(plan.tasks) > 1:
        return True, None
    size = plan.inputs["chunk"]
    return False, (f"its work is one chunk (at most {size} {UNITS[name]} a chunk): runs in this process, "
                   f"unchunked: a local Dask cluster would add ~{CLUSTER_START_S:g} s (its start, the workers' imports; "
                   "bench/README.md) and one chunk cannot use a second worker; --workers N or --chunk runs it "
                   "chunked anyway")


def validate(names: list, args) -> None:
    """Before any work: OptionError for a chunking option that does not apply."""
    given = engaged(args)
    if not given:
        return
    if args.workers is not None and args.scheduler is not None:
        raise options.OptionError("--scheduler", "give --workers or --scheduler, not both")
    if args.grid is not None and "walking" not in names:
        raise options.OptionError("--grid", "an option of the walking study, which is not named "
                                         "(run it with python -m bindings.sweep walking --grid ...)")
    for name in names:
        if name not in CHUNKED:
            raise options.OptionError(given[0], f"the {name} study has no chunked form (only {', '.join(CHUNKED)}): "
                                             f"run it without {' '.join(given)}")
    if "walking" in names:
        if args.grid is None:
            raise options.OptionError(given[0], "the walking study runs chunked only as a grid: give --grid "
                                             "\"NAME=LO:HI:STEP,...\" (or run it without "
                                             f"{' '.join(given)})")
        if getattr(args, "walking_gains", None) is not None:
            raise options.OptionError("--walking-gains", "not with --grid (give the gains in the grid: gain=A|B|C)")
        cells = parse_grid(args.grid)[1]
        if len(cells) > MAX_CELLS:
            raise options.OptionError("--grid", f"{options.count(len(cells))} cells; at most {options.count(MAX_CELLS)}")
    if "robot" in names and getattr(args, "samples", None) is None:
        raise options.OptionError(given[0], "the robot study runs chunked only with --samples N")


# -- the walking grid ------------------------------------------------------------------------------
def _grid_names() -> dict:
    """name -> (kind, checker) of the walker parameters a grid may vary."""
    from ..humanoid import walker
    names = {"gain": ("real", lambda x: walker.in_range("gain", x, 0.0, walker.MAX_GAIN, False, False))}
    for n in ("crouch", "hip_f", "knee_f"):
        names[n] = ("real", functools.partial(lambda n, x: walker.in_range(n, x, *walker.INITIAL_RANGE, False, False), n))
    names["lean_rate"] = ("real", lambda x: walker.in_range("lean_rate", x, *walker.LEAN_RATE_RANGE, False, False))
    names["toe_min"] = ("real", lambda x: walker.in_range("toe_min", x, -math.pi, 0.0, False, True))
    for n, spec in walker.PARAM_SPEC.items():
        if spec[0] in ("real", "int", "bool", "choice"):
            names[n] = (spec[0], functools.partial(walker.check_param, n))
    return names


def _values(name: str, kind: str, text: str) -> list:
    if ":" in text:
        if kind in ("choice", "bool"):
            raise options.OptionError("--grid", f"{name}: a list A|B|C, not a range (it takes {kind} values)")
        parts = text.split(":")
        if len(parts) != 3:
            raise options.OptionError("--grid", f"{name}={text}: a range is LO:HI:STEP")
        try:
            lo, hi, step = (float(p) for p in parts)
        except ValueError:
            raise options.OptionError("--grid", f"{name}={text}: LO, HI and STEP must be numbers") from None
        if not all(map(math.isfinite, (lo, hi, step))) or step <= 0 or hi < lo:
            raise options.OptionError("--grid", f"{name}={text}: need finite LO <= HI and STEP > 0")
        n = int(math.floor((hi - lo) / step + 1e-9)) + 1
        if n > MAX_CELLS:
            raise options.OptionError("--grid", f"{name}={text}: {options.count(n)} values; at most {options.count(MAX_CELLS)}")
        vals = [round(lo + i * step, 12) for i in range(n)]
        if kind == "int":
            vals = [int(round(v)) for v in vals]
        return vals
    out = []
    for item in text.split("|"):
        item = item.strip()
        if kind == "choice":
            out.append(item)
            continue
        try:
            x = float(item)
        except ValueError:
            raise options.OptionError("--grid", f"{name}: {item!r} is not a number") from None
        out.append(int(x) if kind in ("int", "bool") and x == int(x) else x)
    return out


@functools.lru_cache(maxsize=64)
def parse_grid(text: str) -> tuple[tuple, list]:
    """``"gain=800:1200:50,swap_rule=flat|strike"`` -> (((name, values), ...), cells): the cells
    are the product of the values, the first parameter varying slowest. OptionError("--grid")."""
    known = _grid_names()
    axes = []
    for part in [p.strip() for p in text.split(",") if p.strip()]:
        if "=" not in part:
            raise options.OptionError("--grid", f"{part!r}: expected NAME=LO:HI:STEP or NAME=A|B|C")
        name, vals = (s.strip() for s in part.split("=", 1))
        if name not in known:
            raise options.OptionError("--grid", f"unknown walker parameter {name!r}; choose from {', '.join(sorted(known))}")
        if any(name == a for a, _ in axes):
            raise options.OptionError("--grid", f"{name} is given twice: each parameter once")
        kind, check = known[name]
        values = _values(name, kind, vals)
        if not values or len(set(map(str, values))) != len(values):
            raise options.OptionError("--grid", f"{name}: each value once")
        for v in values:
            try:
                check(v)
            except ValueError as exc:
                raise options.OptionError("--grid", str(exc)) from None
        axes.append((name, tuple(values)))
    if not axes:
        raise options.OptionError("--grid", "no parameter: expected NAME=LO:HI:STEP,...")
    cells = [dict(zip([a for a, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]
    return tuple(axes), cells


# the columns of a walking cell's row (bindings.sweep.walking._row, flattened for a table)
WALK_COLUMNS = (("steps", "int64"), ("fell", "bool"), ("fall_t_s", "float64"), ("fall_state", "string"),
                ("fall_reason", "string"), ("t_end_s", "float64"), ("stride_m", "float64"), ("speed_kmh", "float64"),
                ("step_time_s", "float64"), ("double_support_fraction", "float64"), ("limit_cycle_step", "int64"),
                ("limit_cycle_period", "int64"), ("limit_cycle_residual", "float64"), ("drmsi_mean", "float64"),
                ("drmsi_hundredfold_mean", "float64"), ("head_z_mean_m", "float64"), ("knee_s_mean_rad", "float64"),
                ("distance_m", "float64"), ("invariants_ok", "bool"), ("invariants_failed", "string"),
                ("step_sequence", "string"))


def walking_cell(cell: dict, steps: int, max_time) -> dict:
    """One walk at the cell's parameters (the walking study's run: DRMSI every 10 records)."""
    from ..humanoid import gait, walker
    from .walking import _row
    kw = dict(cell)
    gain = float(kw.pop("gain", 1100.0))
    if "toe_min" in kw:
        t = kw.pop("toe_min")
        kw["lower"] = {"q1": t, "q8": t}
    res = gait.run(gain=gain, steps=steps, max_time=max_time, progress=False, **kw)
    s, traj = res["summary"], res["trajectory"]
    r = _row(gain, s, traj)
    swap_q = traj["swap_q"]
    r["distance_m"] = float(swap_q[-1, walker.ROOT[0]] - swap_q[0, walker.ROOT[0]]) if len(swap_q) > 1 else 0.0
    fall = r.pop("fall")
    r["fall_t_s"] = fall["t"] if fall else None
    r["fall_state"] = fall["state"] if fall else None
    r["fall_reason"] = fall["reason"] if fall else None
    r["invariants_failed"] = " ".join(r["invariants_failed"] or [])
    return r


def _param_type(axes) -> dict:
    import pyarrow as pa
    out = {}
    for name, values in axes:
        out[name] = pa.string() if any(isinstance(v, str) for v in values) else \
            (pa.int64() if all(isinstance(v, int) for v in values) else pa.float64())
    return out


def walking_chunk(axes: tuple, cells: list, steps: int, max_time) -> "object":
    """A pyarrow Table: one row per cell, its parameters then WALK_COLUMNS."""
    import pyarrow as pa
    rows = [walking_cell(c, steps, max_time) for c in cells]
    types = _param_type(axes)
    cols, fields = {}, []
    for name, _ in axes:
        cols[name] = pa.array([c[name] for c in cells], type=types[name])
        fields.append(pa.field(name, types[name]))
    for name, t in WALK_COLUMNS:
        typ = {"int64": pa.int64(), "bool": pa.bool_(), "float64": pa.float64(), "string": pa.string()}[t]
        cols[name] = pa.array([r.get(name) for r in rows], type=typ)
        fields.append(pa.field(name, typ))
    return pa.Table.from_arrays(list(cols.values()), schema=pa.schema(fields))


# -- the manipulator grid --------------------------------------------------------------------------
@functools.lru_cache(maxsize=4)
def _builtin(name: str):
    from ..core import Model
    return Model(name)


def arrays_table(d: dict):
    """numpy arrays (1-D, or 2-D: a column per column, NAME.i) as a pyarrow Table."""
    import pyarrow as pa
    cols, names = [], []
    for k, v in d.items():
        v = np.asarray(v)
        if v.ndim == 1:
            cols.append(pa.array(v))
            names.append(k)
        else:
            for i in range(v.shape[1]):
                cols.append(pa.array(np.ascontiguousarray(v[:, i])))
                names.append(f"{k}.{i}")
    return pa.Table.from_arrays(cols, names=names)


def table_arrays(tables: list) -> dict:
    """arrays_table's inverse over the chunks in order: the 2-D arrays put back together."""
    import pyarrow as pa
    t = pa.concat_tables(tables)
    out, multi = {}, {}
    for name in t.column_names:
        col = t.column(name).to_numpy()
        if "." in name:
            k, i = name.rsplit(".", 1)
            multi.setdefault(k, {})[int(i)] = col
        else:
            out[name] = col
    for k, parts in multi.items():
        out[k] = np.column_stack([parts[i] for i in sorted(parts)])
    return out


def manipulator_chunk(model_name: str, lo: float, hi: float, step: float, start: int, stop: int, link: str,
                      hand: str, task_rows: str, hand_rows: str, rtol: float):
    from . import manipulator as M
    axis = M.grid_axis(lo, hi, step)
    n = len(axis)
    idx = np.arange(start, stop)
    q2, q4 = axis[idx // n], axis[idx % n]
    r = _builtin(model_name).reconfiguration_map(M.postures(q2, q4), link, hand, task_rows, hand_rows, rtol)
    return arrays_table({"q2_deg": q2, "q4_deg": q4, "drmm": r["drmm"], "rmm": r["rmm"], "sv_drm": r["sv_drm"],
                         "sv_rme": r["sv_rme"], "rank_drm": r["rank_drm"], "rank_rme": r["rank_rme"]})


# -- the humanoid's postures and crouch depths ---------------------------------------------------
def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def humanoid_chunk(items: list, rtol: float, scheme: str):
    """A pyarrow Table, one row per item of bindings.sweep.humanoid.study_items(): ``drmsi``,
    ``head_z`` and, for a posture, ``measure``: its whole measure() result as JSON (floats as
    repr: they read back to the same bits; the figures need the DRM matrices and positions)."""
    import json
    import pyarrow as pa
    from . import humanoid as Hs
    models = {v: _builtin(m) for v, m in Hs.MODELS.items()}
    drmsi, head, meas = [], [], []
    for item in items:
        r = Hs.measure_item(models, item, rtol, scheme)
        if item[0] == "posture":
            drmsi.append(r["drmsi"])
            head.append(r["positions"][Hs.TASK_POINT][2])
            meas.append(json.dumps(_jsonable(r), allow_nan=True))
        else:
            drmsi.append(r["drmsi"])
            head.append(r["head_z"])
            meas.append(None)
    return pa.Table.from_arrays([pa.array([i[0] for i in items], type=pa.string()),
                                 pa.array(drmsi, type=pa.float64()), pa.array(head, type=pa.float64()),
                                 pa.array(meas, type=pa.string())], names=["kind", "drmsi", "head_z", "measure"])


def humanoid_measured(tables: list) -> list:
    """humanoid_chunk's tables, in order, as the list bindings.sweep.humanoid._study takes."""
    import json
    import pyarrow as pa
    out = []
    for row in pa.concat_tables(tables).to_pylist():
        if row["kind"] == "posture":
            r = json.loads(row["measure"])
            for pt in r["points"].values():
                pt["matrix"] = np.array(pt["matrix"], dtype=float)
            out.append(r)
        else:
            out.append({"drmsi": row["drmsi"], "head_z": row["head_z"]})
    return out


# -- the robot samples -----------------------------------------------------------------------------
def model_sources(folder) -> dict:
    """The files of a model folder a worker needs to build it: {name: bytes} and their hash."""
    from ..core.folder import read_manifest
    d, man = read_manifest(folder)
    m = man["model"]
    files = {name: (d / name).read_bytes() for name in
             ("manifest.json", f"{m}.c", f"{m}_model.c", f"{m}.h", f"{m}_model.h")}
    h = hashlib.sha256()
    for k in sorted(files):
        h.update(k.encode() + b"\0" + files[k] + b"\0")
    return {"sha256": h.hexdigest(), "files": files}


_LOADED: dict = {}


def shipped_model(sources: dict, opt: str):
    """The Model of shipped sources, on a worker: written once to the cache under their hash (a
    temporary folder renamed into place), compiled once (bindings.core.folder), kept for the process."""
    from ..core.folder import cache_dir
    from ..core import Model
    key = (sources["sha256"], opt)
    if key not in _LOADED:
        d = cache_dir() / "shipped" / sources["sha256"][:32]
        if not (d / "manifest.json").is_file():
            d.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=".ship-", dir=d.parent))
            for name, data in sources["files"].items():
                (tmp / name).write_bytes(data)
            try:
                os.rename(tmp, d)
            except OSError:  # another process of this machine was first: the same files
                import shutil
                shutil.rmtree(tmp, ignore_errors=True)
        _LOADED[key] = Model.load(d, opt=opt)
    return _LOADED[key]


def robot_chunk(sources: dict, opt: str, seed: int, lo, hi, start: int, stop: int, link: str, hand: str,
                task_rows: str, hand_rows: str, rtol: float):
    """Postures start..stop of the study's stream (default_rng(seed).random((count, nv)), one
    64-bit draw a value: the generator is advanced start * nv draws) and their measures."""
    model = shipped_model(sources, opt)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    rng = np.random.default_rng(seed)
    rng.bit_generator.advance(start * model.nv)
    Q = lo + (hi - lo) * rng.random((stop - start, model.nv))
    r = model.reconfiguration_map(Q, link, hand, task_rows, hand_rows, rtol)
    return arrays_table({"Q": Q, "drmm": r["drmm"], "rmm": r["rmm"], "rank_drm": r["rank_drm"],
                         "rank_rme": r["rank_rme"], "sv_drm": r["sv_drm"], "sv_rme": r["sv_rme"]})


# -- plans: a study's inputs, chunks and the files derived at the end -------------------------------
class Plan:
    def __init__(self, study, kind, inputs, tasks, derive, describe):
        self.study, self.kind, self.inputs, self.tasks, self.derive, self.describe = \
            study, kind, inputs, tasks, derive, describe


def _spans(total: int, size: int) -> list:
    return [(s, min(s + size, total)) for s in range(0, total, size)]


def _check_chunks(count: int, opt: str = "--chunk") -> None:
    if count > MAX_CHUNKS:
        raise options.OptionError(opt, f"{options.count(count)} chunks; at most {options.count(MAX_CHUNKS)}: use a larger --chunk")


def plan_manipulator(args) -> Plan:
    from . import manipulator as M
    a = M.own(args)
    warnings = M.validate(a)
    axis = M.grid_axis(a.range[0], a.range[1], a.step)
    size = args.chunk or MANIPULATOR_CHUNK
    model = M.MASS_MODELS[a.mass_model]
    inputs = {"model": model, "range": list(a.range), "step": a.step, "link": a.link, "hand": a.hand,
              "task_rows": a.task_rows, "hand_rows": a.hand_rows, "rtol": a.rtol, "chunk": size}
    spans = _spans(len(axis) ** 2, size)
    _check_chunks(len(spans))
    tasks = [((s, e), manipulator_chunk, (model, a.range[0], a.range[1], a.step, s, e, a.link, a.hand, a.task_rows,
                                          a.hand_rows, a.rtol)) for s, e in spans]

    def derive(folder: Path, tables: list, elapsed: float) -> dict:
        res = table_arrays(tables)
        res["Q"] = M.postures(res["q2_deg"], res["q4_deg"])
        summary = M.write_outputs(folder, _builtin(model), axis, res, a, warnings, elapsed)
        M.report(summary, folder)
        return summary
    return Plan("manipulator", "python -m bindings.sweep manipulator", inputs, tasks, derive,
                lambda inp: {"postures": [inp[0], inp[1]]})


def plan_walking(args) -> Plan:
    from ..humanoid import walker
    axes, cells = parse_grid(args.grid)
    steps = int(getattr(args, "walking_steps", None) or 200)
    max_time = getattr(args, "walking_max_time", None)
    figures = not getattr(args, "walking_no_figures", False)
    size = args.chunk or WALKING_CHUNK
    inputs = {"grid": [[n, list(v)] for n, v in axes], "steps": steps, "max_time": max_time, "chunk": size}
    spans = _spans(len(cells), size)
    _check_chunks(len(spans))
    tasks = [((s, e), walking_chunk, (axes, cells[s:e], steps, max_time)) for s, e in spans]

    def derive(folder: Path, tables: list, elapsed: float) -> dict:
        import pyarrow as pa
        t = pa.concat_tables(tables)
        output.atomic_write(folder / "grid.parquet", lambda fh: fh.write(_store.table_bytes(t)))
        output.write_text(folder / "grid.csv", table_csv(t))
        rows = t.to_pylist()
        written = ["grid.csv", "grid.parquet"]
        if figures:
            written += walking_figure(folder, axes, rows)
        walked = [r for r in rows if not r["fell"] and r["invariants_ok"]]
        best = max(rows, key=lambda r: (not r["fell"] and r["invariants_ok"], r["distance_m"]))
        summary = {"study": "walking", "mode": "grid", "grid": {n: list(v) for n, v in axes},
                   "grid_order": [n for n, _ in axes], "cells": len(rows), "steps_requested": steps,
                   "max_time_s": max_time, "walked_without_fall_invariants_met": len(walked),
                   "invariants_failed_cells": sum(1 for r in rows if not r["invariants_ok"]),
                   "best_by_distance": best, "compute_wall_s": elapsed, "model": walker.MODEL,
                   "files": ["grid.csv", "grid.parquet", "summary.json"] + written[2:]}
        output.write_json(folder / "summary.json", summary)
        print(f"walking grid ({len(rows)} cells of {', '.join(n for n, _ in axes)}; {steps} steps asked): "
              f"{len(walked)} walked without a fall with every invariant met; wrote {folder}/")
        return summary
    return Plan("walking", "python -m bindings.sweep walking", inputs, tasks, derive,
                lambda inp: {"cells": cells[inp[0]:inp[1]]})


def plan_robot(args) -> Plan:
    from . import robot as R
    from ..core import Model
    R.validate(args)
    a = R.own(args)
    src = model_sources(a.model)
    from ..core.folder import read_manifest
    _, man = read_manifest(a.model)
    lo, hi = R.sampling_box(man)
    size = args.chunk or ROBOT_CHUNK
    opt = "-" + a.robot_opt
    inputs = {"model_sources_sha256": src["sha256"], "samples": a.samples, "seed": a.seed, "link": a.link,
              "hand": a.hand, "task_rows": a.task_rows, "hand_rows": a.hand_rows, "rtol": a.rtol, "opt": opt,
              "chunk": size}
    spans = _spans(a.samples, size)
    _check_chunks(len(spans))
    tasks = [((s, e), robot_chunk, (src, opt, a.seed, lo.tolist(), hi.tolist(), s, e, a.link, a.hand, a.task_rows,
                                    a.hand_rows, a.rtol)) for s, e in spans]

    def derive(folder: Path, tables: list, elapsed: float) -> dict:
        s = table_arrays(tables)
        s["seconds"] = elapsed
        t0 = time.perf_counter()
        model = Model.load(a.model, opt=opt)
        summary = R._study(folder, model, a, time.perf_counter() - t0, samples=s)
        summary["samples"]["method"] = (f"Model.reconfiguration_map in chunks of {size} postures "
                                        "(bindings.sweep.chunked; seconds: the chunks' wall time)")
        output.write_json(folder / "summary.json", summary)
        R._say(summary, folder)
        return summary
    return Plan("robot", R.KIND, inputs, tasks, derive, lambda inp: {"postures": [inp[0], inp[1]]})


def plan_humanoid(args) -> Plan:
    from . import humanoid as Hs
    scheme, rtol, names, steps = Hs.study_options(args)
    items = Hs.study_items(names, steps)
    size = args.chunk or HUMANOID_CHUNK
    inputs = {"postures": names, "crouch_steps": steps, "weights": scheme, "rtol": rtol,
              "models": dict(Hs.MODELS), "chunk": size}
    spans = _spans(len(items), size)
    _check_chunks(len(spans))
    tasks = [((s, e), humanoid_chunk, (items[s:e], rtol, scheme)) for s, e in spans]

    def derive(folder: Path, tables: list, elapsed: float) -> dict:
        models = {v: _builtin(m) for v, m in Hs.MODELS.items()}
        summary = Hs._study(folder, models, names, scheme, rtol, steps, True, measured=humanoid_measured(tables))
        summary["seconds"] = elapsed
        output.write_json(folder / "summary.json", summary)
        Hs.report(summary, folder)
        return summary
    return Plan("humanoid", Hs.KIND, inputs, tasks, derive,
                lambda inp: {"measures": [inp[0], inp[1]], "first": _item_text(items[inp[0]]),
                             "last": _item_text(items[inp[1] - 1])})


def _item_text(item) -> str:
    kind, name, v, a = item
    return f"{name} ({v})" if kind == "posture" else f"crouch {a!r} ({v})"


PLANS = {"manipulator": plan_manipulator, "humanoid": plan_humanoid, "walking": plan_walking, "robot": plan_robot}


def table_csv(t) -> str:
    """A table as CSV: floats as repr (round-trip), None as empty, bools as 0/1."""
    def fmt(v):
        if v is None:
            return ""
        if isinstance(v, bool):
            return str(int(v))
        if isinstance(v, float):
            return repr(v)
        s = str(v)
        return f'"{s}"' if ("," in s or '"' in s) else s
    lines = [",".join(t.column_names)]
    for r in t.to_pylist():
        lines.append(",".join(fmt(r[c]) for c in t.column_names))
    return "\n".join(lines) + "\n"


def walking_figure(folder: Path, axes: tuple, rows: list) -> list:
    """grid.png: steps walked and distance over the grid (a heatmap over the first two parameters,
    averaged over the others; a line over a single one)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    names = [n for n, _ in axes]
    for ax, key, label in ((axs[0], "steps", "steps walked"), (axs[1], "distance_m", "distance [m]")):
        if len(axes) == 1:
            xs = list(axes[0][1])
            ys = [r[key] for r in rows]
            numeric = not any(isinstance(x, str) for x in xs)
            ax.plot(xs if numeric else range(len(xs)), ys, "o-")
            if not numeric:
                ax.set_xticks(range(len(xs)), xs)
            ax.set_xlabel(names[0])
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        else:
            (n0, v0), (n1, v1) = axes[0], axes[1]
            acc = np.zeros((len(v0), len(v1)))
            cnt = np.zeros_like(acc)
            i0 = {str(v): i for i, v in enumerate(v0)}
            i1 = {str(v): i for i, v in enumerate(v1)}
            for r in rows:
                i, j = i0[str(r[n0])], i1[str(r[n1])]
                acc[i, j] += r[key] or 0.0
                cnt[i, j] += 1
            im = ax.imshow((acc / np.maximum(cnt, 1)).T, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(v0)), [f"{v:g}" if not isinstance(v, str) else v for v in v0], rotation=90)
            ax.set_yticks(range(len(v1)), [f"{v:g}" if not isinstance(v, str) else v for v in v1])
            ax.set_xlabel(n0)
            ax.set_ylabel(n1)
            fig.colorbar(im, ax=ax, shrink=0.85)
            extra = f" (mean over {', '.join(names[2:])})" if len(names) > 2 else ""
            ax.set_title(label + extra, fontsize=10)
    fig.suptitle(f"walking grid: {len(rows)} cells", fontsize=10)
    output.save_figure(fig, folder / "grid.png")
    plt.close(fig)
    return ["grid.png"]


# -- running ---------------------------------------------------------------------------------------
class Outcome(dict):
    """A chunked study's result: the derived summary, or the failed chunks."""


def run(name: str, out: Path, args, runner: cluster.Runner) -> dict:
    """The study ``name`` chunked into ``out/<name>`` (a bindings.runner.store folder). Returns the
    summary, with ``failed_chunks`` (a count) when some chunks failed (then nothing is derived)."""
    plan = PLANS[name](args)
    folder = Path(out) / name
    keyed = []
    version = _store.code_version()
    skey = _store.study_key(name, plan.inputs, version)
    for i, (inp, fn, fargs) in enumerate(plan.tasks):
        keyed.append((_store.chunk_key(name, skey, i, {"span": list(inp)}), plan.describe(inp), fn, fargs))
    store = _store.Store(folder, plan.kind, name, plan.inputs, [(k, d) for k, d, _, _ in keyed], version)
    store.open(resume=bool(getattr(args, "resume", False)))
    todo = [(k, fn, fargs) for k, _d, fn, fargs in keyed if k not in store.done]
    quiet = bool(getattr(args, "quiet", False))
    if not quiet:
        cluster.say(f"{name}: {len(keyed)} chunks, {store.resumed} already in {folder}, {len(todo)} to compute "
                    f"({runner.describe()})")
    failures = []

    def done(key, table):
        store.add(key, table)

    def failed(key, exc):
        text = cluster.describe_error(exc)
        store.fail(key, text)
        failures.append((key, text))

    t0 = time.perf_counter()
    try:
        runner.run(todo, done, failed, desc=f"{name} chunks")
    finally:  # the manifest as of the last chunk, also after Ctrl-C
        store.write_manifest()
    elapsed = time.perf_counter() - t0
    if failures:
        for key, text in failures:
            inp = store.chunks[store.index[key]][1]
            print(f"python -m bindings.sweep {name}: chunk {key} {_short(inp)} failed: {text}", file=sys.stderr)
        print(f"python -m bindings.sweep {name}: {len(failures)} of {len(keyed)} chunks failed; the other "
              f"{len(store.done)} are in {folder}/chunks (see {folder}/{_store.MANIFEST}); a re-run computes only "
              "the missing ones", file=sys.stderr)
        return Outcome(failed_chunks=len(failures))
    summary = plan.derive(folder, store.tables(), elapsed)
    files = summary.get("files") or []
    store.finish(files, extra={"compute_wall_s": elapsed, "resumed_chunks": store.resumed,
                               "where": runner.describe()})
    return Outcome(summary)


def _short(inp) -> str:
    import json
    s = json.dumps(inp, sort_keys=True)
    return s if len(s) <= 300 else s[:297] + "..."


def make_runner(args) -> cluster.Runner:
    return cluster.Runner(workers=getattr(args, "workers", None), scheduler=getattr(args, "scheduler", None),
                          quiet=bool(getattr(args, "quiet", False)))


__all__ = ["add_arguments", "engaged", "validate", "run", "make_runner", "parse_grid", "with_defaults"]

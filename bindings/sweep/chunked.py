"""The studies cut into chunks, run by bindings.runner.cluster and kept in a bindings.runner.store
folder: the options that ask for it, the choice between a chunked and an in-process run, and the
run. What a study's chunks are is the study's own (its ``plan(args)``, beside its other code).

By default every study whose work is more than one chunk runs this way on a local Dask cluster
of N processes, N = the cores (``--workers N`` to choose, ``--workers 0`` serially in this
process, ``--scheduler URL`` on an existing cluster); a study whose work is one chunk runs
in-process, unchunked, saying so on stderr (mode(): a cluster's start costs more than one chunk,
and one chunk cannot use a second worker). Any chunking option (``--workers``, ``--scheduler``,
``--resume``, ``--chunk``, and a study's own, as the walking study's ``--grid``) makes every named
study run chunked. A study module that runs chunked has:

- ``UNIT`` (what it counts: "postures", ...) and ``CHUNK`` (its default chunk size);
- ``plan(args) -> Plan``: its inputs, its chunks as (span, function, arguments), the files
  derived from the finished chunks (written into the store being built, named as the folder it
  will become), and what each chunk covers in words;
- ``in_process(args)``: None, or why the study runs in this process whatever its size;
- ``chunked_checks(args, given)``: OptionError for options that a chunked run of it refuses;
- ``ENGAGE`` (optional): its own options that ask for a chunked run, as (attribute, flag).
"""
from __future__ import annotations

import argparse
import functools
import json
import re
import sys
import time
from pathlib import Path

import numpy as np

from ..cli import options, output
from ..runner import cluster
from ..runner import store as _store

MAX_CHUNKS = 100_000
# the options that make every named study run chunked, as their attributes and flags
ENGAGE = (("workers", "--workers"), ("scheduler", "--scheduler"), ("resume", "--resume"), ("chunk", "--chunk"))


def add_arguments(ap: argparse.ArgumentParser, studies: dict) -> None:
    g = ap.add_argument_group("chunked runs on a Dask cluster (manipulator, walking --grid, robot --samples)")
    g.add_argument("--workers", type=options.integer(0, 1024), default=None, metavar="N",
                   help="a local Dask cluster of N worker processes (default: the cores; a study whose work "
                        "is one chunk then runs in this process, unchunked, saying so); 0: the chunks run "
                        "serially in this process")
    g.add_argument("--scheduler", type=scheduler_address, default=None, metavar="tcp://HOST:PORT",
                   help="an existing dask.distributed scheduler (dask scheduler; dask worker tcp://HOST:PORT); "
                        "PORT in 1..65535")
    g.add_argument("--connect-timeout", type=options.finite_float(0.0, 3600.0, lo_open=True), default=None,
                   metavar="SECONDS",
                   help=f"with --scheduler: how long to wait for it to answer, then for its first worker, in "
                        f"(0, 3600] (default {cluster.CONNECT_TIMEOUT_S:g}); past it the run stops in one line, "
                        "exit status 2")
    g.add_argument("--resume", action="store_true",
                   help="resume the store in DIR/.<study>.partial or DIR/<study> (a client killed or "
                        "interrupted mid-run): refused unless it holds a run of the same inputs and code; a kept "
                        "chunk whose bytes do not match the hash in its file name is computed again")
    sizes = ", ".join(f"{name} {mod.CHUNK}" for name, mod in studies.items() if hasattr(mod, "plan"))
    g.add_argument("--chunk", type=options.integer(1, 10_000_000), default=None, metavar="N",
                   help=f"a chunk's size: postures, measures or walking cells (default {sizes})")


def scheduler_address(text: str) -> str:
    m = re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(:(\d{1,5}))?/?", text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected a scheduler address like tcp://HOST:PORT, got {text!r}")
    if m.group(3) is not None and not 1 <= int(m.group(3)) <= 65535:
        raise argparse.ArgumentTypeError(f"the port must be in 1..65535, got {m.group(3)} in {text!r}")
    return text


def _engage(studies: dict) -> tuple:
    return ENGAGE + tuple(e for mod in studies.values() for e in getattr(mod, "ENGAGE", ()))


def engaged(args, studies: dict) -> list[str]:
    """The chunking options given (empty: the studies run in-process)."""
    out = []
    for name, flag in _engage(studies):
        v = getattr(args, name, None)
        if v is not None and v is not False:
            out.append(flag)
    return out


def mode(name: str, mod, args, studies: dict) -> tuple[bool, str | None]:
    """(whether the study ``name`` (module ``mod``) runs chunked, a note saying why not). With a
    chunking option every named study runs chunked (validate() refused those that cannot). Without
    one (the default: a local cluster of the cores) a study runs chunked when its work is more than
    one chunk; one chunk cannot use a second worker, and starting the cluster costs more than the
    chunk: that study runs in this process, unchunked (the same numbers and files, the study's
    run()), and the note says so."""
    if engaged(args, studies):
        return True, None
    note = mod.in_process(args)
    if note:
        return False, note
    plan = mod.plan(args)
    if len(plan.tasks) > 1:
        return True, None
    size = plan.inputs["chunk"]
    return False, (f"its work is one chunk (at most {size} {mod.UNIT} a chunk): runs in this process, "
                   "unchunked: a local Dask cluster would add its start and the workers' imports "
                   "(bench/README.md, bench-cluster) and one chunk cannot use a second worker; --workers N "
                   "or --chunk runs it chunked anyway")


def validate(names: list, args, studies: dict) -> None:
    """Before any work: OptionError for a chunking option that does not apply."""
    if getattr(args, "connect_timeout", None) is not None and getattr(args, "scheduler", None) is None:
        raise options.OptionError("--connect-timeout", "only with --scheduler (a local cluster is started here, "
                                                       "not connected to)")
    given = engaged(args, studies)
    if not given:
        return
    if args.workers is not None and args.scheduler is not None:
        raise options.OptionError("--scheduler", "give --workers or --scheduler, not both")
    for name, mod in studies.items():  # a study's own chunking option, the study not named
        for attr, flag in getattr(mod, "ENGAGE", ()):
            if getattr(args, attr, None) is not None and name not in names:
                raise options.OptionError(flag, f"an option of the {name} study, which is not named "
                                                f"(run it with python -m bindings.sweep {name} {flag} ...)")
    chunkable = [n for n, m in studies.items() if hasattr(m, "plan")]
    for name in names:
        if name not in chunkable:
            raise options.OptionError(given[0], f"the {name} study has no chunked form (only "
                                                f"{', '.join(chunkable)}): run it without {' '.join(given)}")
        studies[name].chunked_checks(args, given)


# -- what a study's plan is made of ----------------------------------------------------------------
class Plan:
    """A study's chunked run: ``inputs`` (what its results depend on, the store's key), ``tasks``
    [(span, function, arguments)], ``derive(folder, tables, elapsed, shown) -> summary`` (the
    files made from the finished chunks, in order, into ``folder``; ``shown``: the folder it
    becomes, as said on stdout) and ``describe(span) -> dict`` (a chunk in words)."""

    def __init__(self, study, kind, inputs, tasks, derive, describe):
        self.study, self.kind, self.inputs, self.tasks, self.derive, self.describe = \
            study, kind, inputs, tasks, derive, describe


def spans(total: int, size: int) -> list:
    """[(start, stop)] of ``total`` items in chunks of ``size``; OptionError past MAX_CHUNKS."""
    out = [(s, min(s + size, total)) for s in range(0, total, size)]
    if len(out) > MAX_CHUNKS:
        raise options.OptionError("--chunk", f"{options.count(len(out))} chunks; at most "
                                             f"{options.count(MAX_CHUNKS)}: use a larger --chunk")
    return out


@functools.lru_cache(maxsize=4)
def builtin(name: str):
    """A built-in model, once per process (a worker computes many chunks)."""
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


# -- running ---------------------------------------------------------------------------------------
class Outcome(dict):
    """A chunked study's result: the derived summary, or the failed chunks."""


def run(name: str, mod, out: Path, args, runner: cluster.Runner) -> dict:
    """The study ``name`` (module ``mod``) chunked into ``out/<name>`` (a bindings.runner.store
    folder). The store is built in ``out/.<name>.partial`` (bindings.runner.store.partial_of), the
    previous ``out/<name>`` left as it is (its verified chunks of the same inputs reused as hard
    links), and replaces ``out/<name>`` as a whole, by one rename, once complete; an interrupted
    or failed run leaves the partial store for a re-run or ``--resume``. Returns the summary, with
    ``failed_chunks`` (a count) when some chunks failed (then nothing is derived)."""
    plan = mod.plan(args)
    final = Path(out) / name
    folder = _store.partial_of(final)
    keyed = []
    version = _store.code_version()
    skey = _store.study_key(name, plan.inputs, version)
    for i, (inp, fn, fargs) in enumerate(plan.tasks):
        keyed.append((_store.chunk_key(name, skey, i, {"span": list(inp)}), plan.describe(inp), fn, fargs))
    store = _store.Store(folder, plan.kind, name, plan.inputs, [(k, d) for k, d, _, _ in keyed], version)
    store.open(resume=bool(getattr(args, "resume", False)), seed=final if final.is_dir() else None)
    todo = [(k, fn, fargs) for k, _d, fn, fargs in keyed if k not in store.done]
    quiet = bool(getattr(args, "quiet", False))
    if store.rejected:  # said whatever --quiet: a store that was damaged is news
        shown = ", ".join(Path(f).name for f in store.rejected[:3]) + (", ..." if len(store.rejected) > 3 else "")
        print(f"python -m bindings.sweep {name}: {len(store.rejected)} chunk file(s) whose bytes do not match the "
              f"hash in their name (damaged, or another chunk's file): computed again ({shown})", file=sys.stderr)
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
              f"{len(store.done)} are in {folder}/chunks (see {folder}/{_store.MANIFEST}); {final} is as it was; "
              "a re-run computes only the missing ones", file=sys.stderr)
        return Outcome(failed_chunks=len(failures))
    summary = plan.derive(folder, store.tables(), elapsed, final)
    files = summary.get("files") or []
    store.finish(files, extra={"compute_wall_s": elapsed, "resumed_chunks": store.resumed,
                               "where": runner.describe()})
    output.swap_in(folder, final)  # the previous output goes only now, in one rename
    return Outcome(summary)


def _short(inp) -> str:
    s = json.dumps(inp, sort_keys=True)
    return s if len(s) <= 300 else s[:297] + "..."


def make_runner(args) -> cluster.Runner:
    return cluster.Runner(workers=getattr(args, "workers", None), scheduler=getattr(args, "scheduler", None),
                          quiet=bool(getattr(args, "quiet", False)),
                          connect_timeout=getattr(args, "connect_timeout", None) or cluster.CONNECT_TIMEOUT_S)

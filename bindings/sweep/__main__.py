"""``python -m bindings.sweep [STUDY ...] [--out DIR] [options]``

Reproduces the paper's studies and writes numbers and figures under ``DIR/<study>/``
(default ``./out``). With no study named, the paper's studies run with their defaults
(manipulator, humanoid, walking); the robot study (any robot: ``robot --model DIR --hand POINT
--link POINT``, docs/robot-study.md) runs only when named, since it needs a model folder.

Every option is checked, and every study folder proved writable, before any study starts: a bad
one is one line on stderr and exit status 2. Each study folder is written as a temporary sibling
(``DIR/.<study>.tmp-<pid>-...``) and replaces ``DIR/<study>`` as a whole when the study is
complete; Ctrl-C leaves the previous folder as it was (exit status 130). A walking run whose
physical invariants fail exits with status 3.

Studies whose work is more than one chunk run chunked (bindings.sweep.chunked) on a local Dask
cluster of the cores by default (``--workers N``, ``--workers 0`` serially here, ``--scheduler
tcp://HOST:PORT``, bounded by ``--connect-timeout``): their folder is then a store of Parquet
chunks, built in ``DIR/.<study>.partial`` and renamed to ``DIR/<study>`` when complete, the previous
folder left as it was until then; on Ctrl-C the partial store is kept so that ``--resume`` computes
only the missing ones, after checking every kept chunk against the hash in its file name (a
damaged one is computed again, said on stderr); exit status 4 if a chunk failed. A study whose
work is one chunk runs in this process as described above, and says so on stderr.

One run at a time writes a study folder: a second run into it is refused in one line naming the
first one's pid (exit status 2), through a lock (``DIR/.<study>.lock``) that the system releases
when the first run ends, however it ends.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
from pathlib import Path

from ..cli import extras, options, output
from ..core import DrmError
from ..runner import cluster
from ..runner import store as _store
from . import chunked as _chunked
from .common import add_task_arguments

# studies in the order they run; every one must be importable (an installation that lost one is
# broken, and says so, rather than running the others and exiting 0)
STUDIES = ("manipulator", "humanoid", "walking", "robot", "humanoids")
# what runs when no study is named: the paper's studies (robot needs --model, so it is named)
DEFAULT = ("manipulator", "humanoid", "walking")
PROG = "python -m bindings.sweep"


def _available() -> dict:
    return {name: importlib.import_module(f"{__package__}.{name}") for name in STUDIES}


def main(argv=None) -> int:
    if extras.require("studies", PROG):  # every study draws its figures (and shows its progress)
        return extras.EXIT_MISSING
    try:
        studies = _available()
    except ModuleNotFoundError as exc:
        print(f"{PROG}: error: the study module {exc.name} cannot be imported ({exc}): the installation is "
              "incomplete", file=sys.stderr)
        return 2
    ap = options.Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", nargs="*",
                    help=f"studies to run, from {', '.join(studies)} (default: {', '.join(DEFAULT)}; "
                         "robot runs only when named: it needs --model)")
    ap.add_argument("--out", type=Path, default=Path("out"),
                    help="output folder (default ./out): each study replaces DIR/<study> as a whole")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    add_task_arguments(ap)
    for mod in studies.values():
        mod.add_arguments(ap)
    _chunked.add_arguments(ap, studies)
    args = ap.parse_args(argv)
    names = args.study or [n for n in DEFAULT if n in studies]
    unknown = [n for n in names if n not in studies]
    if unknown:
        ap.error(f"argument study: unknown study {unknown[0]!r}; choose from {', '.join(studies)}")
    if len(set(names)) != len(names):
        ap.error("argument study: each study once")
    # an option of a study that is not named would be silently ignored: refuse it
    for name, mod in studies.items():
        given = getattr(mod, "given", None)
        opts = given(args) if name not in names and given else []
        if opts:
            ap.error(f"argument {opts[0]}: an option of the {name} study, which is not named "
                     f"(run it with {PROG} {name} ...)")
    # everything that can be refused is refused here, before any study runs
    for name in names:
        try:
            warnings = studies[name].validate(args)
        except options.OptionError as exc:
            ap.error(str(exc))
        except ValueError as exc:  # a check of bindings.core's, in a study's own words
            ap.error(f"{name}: {exc}")
        for w in warnings:
            options.warn(PROG, w)
    try:  # --workers, --scheduler, --grid...: chunked runs (bindings.sweep.chunked), refused where they do not apply
        _chunked.validate(names, args, studies)
    except options.OptionError as exc:
        ap.error(str(exc))
    # which studies run chunked (bindings.sweep.chunked: on --workers N, the cores by default, or
    # --scheduler) and which in this process, unchunked; every one that runs in-process says why
    try:
        modes = {name: _chunked.mode(name, studies[name], args, studies) for name in names}
    except options.OptionError as exc:
        ap.error(str(exc))
    if any(chunked for chunked, _ in modes.values()) and \
            extras.require("cluster", PROG, "a chunked run (" + ", ".join(n for n in names if modes[n][0]) + ")"):
        return extras.EXIT_MISSING
    folders = folders_of(args.out, names)
    for name in names:
        try:
            output.check_out_folder(folders[name], f"{PROG} {name}", studies[name].LEGACY)
        except output.OutputError as exc:
            ap.error(f"argument --out: {exc}")
    for name in names:
        partial = _store.partial_of(folders[name])
        if args.resume and modes[name][0] and not any((f / _store.MANIFEST).is_file() for f in (partial, folders[name])):
            ap.error(f"argument --resume: {folders[name]} holds no study store (no {_store.MANIFEST}, nor in "
                     f"{partial}): nothing to resume")
    with contextlib.ExitStack() as locks:
        for name in names:  # one run at a time in a study folder; the OS lets go when this process ends
            try:
                locks.enter_context(output.locked(folders[name]))
            except output.OutputError as exc:
                ap.error(f"argument --out: {exc}")
        return _run(names, studies, modes, folders, args)


def _run(names, studies, modes, folders, args) -> int:
    started = output.mark()
    status = 0
    done = []
    runner = None
    try:
        for name in names:
            chunked, note = modes[name]
            if note and not args.quiet:
                print(f"{name}: {note}", file=sys.stderr)
            if chunked:
                if runner is None:
                    started_runner = _start_runner(args)
                    if isinstance(started_runner, int):  # its one line is printed
                        return started_runner
                    runner = started_runner
                st = _run_chunked(name, studies[name], folders[name], args, runner)
                if st == cluster.EXIT_CHUNKS:
                    status = st
                elif st:
                    return st
                done.append(folders[name])
                continue
            try:
                res = studies[name].run(args.out, args)
            except (KeyboardInterrupt, ValueError, OSError, DrmError) as exc:
                return options.run_failure(PROG, exc, folders[name], started, done, label=f"{name}: ")
            done.append(folders[name])
            # a simulation whose physical invariants fail is no result: say so, exit 3 (as bindings.walk)
            if isinstance(res, dict) and res.get("invariants_all_ok") is False:
                print(f"{PROG}: {name}: a physical invariant failed (see {folders[name]}/comparison.md): "
                      "the results are not physical", file=sys.stderr)
                status = options.EXIT_INVARIANT
    finally:
        if runner is not None:
            runner.__exit__(None, None, None)
    return status


def folders_of(out: Path, names) -> dict:
    return {name: out / name for name in names}


def _start_runner(args):
    """The runner of the chunked studies, started (a local cluster, a scheduler's client), or the
    exit status 2 (one line) of a scheduler that cannot be reached, 130 on Ctrl-C."""
    runner = _chunked.make_runner(args)
    try:
        return runner.__enter__()
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted while starting {runner.describe()}: nothing computed", file=sys.stderr)
        return options.EXIT_INTERRUPTED
    except cluster.ClusterError as exc:
        return options.fail(PROG, f"argument --scheduler: {exc}" if args.scheduler else str(exc))


def _run_chunked(name, mod, folder, args, runner) -> int:
    """One study chunked on ``runner``: 0, EXIT_CHUNKS if a chunk failed (the others are kept), 2
    and one line for a refused store, 130 on Ctrl-C (the finished chunks are kept)."""
    try:
        res = _chunked.run(name, mod, args.out, args, runner)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted: {folder} is as it was; the finished chunks are kept in "
              f"{_store.partial_of(folder)}/chunks: run the same command with --resume to compute only the "
              "missing ones", file=sys.stderr)
        return options.EXIT_INTERRUPTED
    except (_store.StoreError, cluster.ClusterError) as exc:
        return options.fail(PROG, f"{name}: {exc}")
    except (ValueError, OSError, DrmError) as exc:
        return options.run_failure(PROG, exc, folder, output.mark(), label=f"{name}: ")
    return cluster.EXIT_CHUNKS if res.get("failed_chunks") else 0


def _main() -> int:
    """main(), with a Ctrl-C that it does not handle itself (while the modules load, before any
    study starts) one line and exit status 130, not a traceback."""
    try:
        return main()
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted before any study started: nothing written", file=sys.stderr)
        return options.EXIT_INTERRUPTED


if __name__ == "__main__":
    raise SystemExit(_main())

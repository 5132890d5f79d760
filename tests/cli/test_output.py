"""The command lines: python -m bindings.sweep, python -m bindings.walk, python -m bindings.walk_search.

1. Every bad option, and every unusable output folder, is refused before any work: one line on
   stderr in argparse's format (``prog: error: argument --opt: ...``) naming the option and what
   it allows, exit status 2, no traceback. The heavy steps are replaced by a tripwire, so a case
   that reaches them fails.
2. One run, one folder: a run writes a temporary sibling and renames it into place when complete.
   An interrupted run (Ctrl-C, a full disk) leaves the previous folder byte-identical and no
   temporary folder; a completed re-run leaves no file of the old run.
"""
from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from bindings.cli import output as _io
from bindings import walk, walk_search
from bindings.figures import walk as walk_figs
from bindings.humanoid import gait
from bindings.humanoid import search as search_lib
from bindings.sweep import __main__ as sweep
from bindings.sweep import humanoid, manipulator, walking

ROOT = Path(__file__).resolve().parents[1]
MAINS = {"sweep": sweep.main, "walk": walk.main, "search": walk_search.main}
PROGS = {"sweep": "python -m bindings.sweep", "walk": "python -m bindings.walk",
         "search": "python -m bindings.walk_search"}
FAST_WALK = ["--steps", "2", "--max-time", "3", "--no-figures", "--drmsi-every", "0", "--no-progress"]


def call(which: str, argv: list, capsys) -> tuple:
    """(exit status, stdout, stderr) of the CLI's main(argv), in-process"""
    try:
        rc = MAINS[which](argv)
    except SystemExit as exc:  # argparse's own errors
        rc = exc.code
    except KeyboardInterrupt:  # would end pytest's session, not fail the test
        pytest.fail("a Ctrl-C escaped main()")
    out, err = capsys.readouterr()
    return rc, out, err


def one_line(err: str) -> str:
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


def snapshot(folder: Path) -> dict:
    """every file under folder (hidden ones too) -> its bytes"""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def leftovers(parent: Path) -> list:
    """temporary or set-aside folders a run left in parent"""
    return sorted(p.name for p in parent.rglob(".*") if ".tmp-" in p.name or ".old-" in p.name)


@pytest.fixture
def tripwire(monkeypatch):
    """The heavy step of every study and command: a refused case must never get there."""
    def boom(*a, **k):
        raise AssertionError("the work started before the options were refused")
    for mod, name in ((manipulator, "compute"), (humanoid, "_study"), (walking, "_study"), (walk, "run"),
                      (walk_search, "search"), (walk_search, "ablate")):
        monkeypatch.setattr(mod, name, boom)


# -- 1. bad options: one line naming the option, exit 2, before any work ------------------------------
# (CLI, arguments, the words the line must hold: the option and what it allows)
BAD = [
    # the sweep: the manipulator study
    ("sweep", ["manipulator", "--step", "nan"], ["argument --step:", "(0, 360]", "'nan'"]),
    ("sweep", ["manipulator", "--step", "inf"], ["argument --step:", "(0, 360]"]),
    ("sweep", ["manipulator", "--step", "-1"], ["argument --step:", "(0, 360]"]),
    ("sweep", ["manipulator", "--step", "0"], ["argument --step:", "(0, 360]"]),
    ("sweep", ["manipulator", "--range", "0", "1", "--step", "2"], ["argument --step:", "no grid point",
                                                                    "--range 0 1"]),
    ("sweep", ["manipulator", "--range", "10", "5"], ["argument --range:", "LO must be below HI"]),
    ("sweep", ["manipulator", "--range", "nan", "180"], ["argument --range:", "[-360, 360]"]),
    ("sweep", ["manipulator", "--range", "0", "inf"], ["argument --range:", "[-360, 360]"]),
    ("sweep", ["manipulator", "--range", "-inf", "180"], ["argument --range:", "[-360, 360]", "'-inf'"]),
    ("sweep", ["manipulator", "--step", "0.01"], ["argument --step:", "323 964 001 postures", "GB",
                                                  "the limit is --max-memory 1 GB", "larger --step"]),
    ("sweep", ["manipulator", "--max-memory", "nan"], ["argument --max-memory:", "(0, 10000]"]),
    ("sweep", ["manipulator", "--rtol", "nan"], ["argument --rtol:", "[0, 1)"]),
    ("sweep", ["manipulator", "--rtol", "-1e-9"], ["argument --rtol:", "[0, 1)"]),
    ("sweep", ["manipulator", "--task-rows", "q"], ["argument --task-rows:", "x y z wx wy wz"]),
    ("sweep", ["manipulator", "--task-rows", "xwz"], ["argument --task-rows:", "x y z wx wy wz"]),
    ("sweep", ["manipulator", "--task-rows", ""], ["argument --task-rows:", "x y z wx wy wz"]),
    ("sweep", ["manipulator", "--hand-rows", "xx"], ["argument --hand-rows:", "each row once"]),
    ("sweep", ["manipulator", "--link", "tip9"], ["argument --link:", "tip1"]),
    ("sweep", ["manipulator", "--hand", ""], ["argument --hand:", "tip4"]),
    # the humanoid study
    ("sweep", ["humanoid", "--humanoid-rtol", "inf"], ["argument --humanoid-rtol:", "[0, 1)"]),
    ("sweep", ["humanoid", "--humanoid-crouch-steps", "1"], ["argument --humanoid-crouch-steps:", "[2, 10000]"]),
    ("sweep", ["humanoid", "--humanoid-crouch-steps", "nan"], ["argument --humanoid-crouch-steps:", "integer"]),
    ("sweep", ["humanoid", "--humanoid-postures", "crouched", "crouched"], ["argument --humanoid-postures:",
                                                                           "twice"]),
    # the walking study
    ("sweep", ["walking", "--walking-gains", "1100", "1100"], ["argument --walking-gains:", "1100 is given twice"]),
    ("sweep", ["walking", "--walking-gains", "1100", "1100.0000001"], ["argument --walking-gains:", "twice"]),
    ("sweep", ["walking", "--walking-gains", "nan"], ["argument --walking-gains:", "[0, 1e6]"]),
    ("sweep", ["walking", "--walking-gains", "-5"], ["argument --walking-gains:", "[0, 1e6]"]),
    ("sweep", ["walking", "--walking-steps", "0"], ["argument --walking-steps:", "[1, 100000]"]),
    ("sweep", ["walking", "--walking-steps", "nan"], ["argument --walking-steps:", "[1, 100000]"]),
    ("sweep", ["walking", "--walking-max-time", "nan"], ["argument --walking-max-time:", "(0, 1e6]"]),
    ("sweep", ["walking", "--walking-max-time", "-1"], ["argument --walking-max-time:", "(0, 1e6]"]),
    ("sweep", ["walking", "--walking-max-time", "inf"], ["argument --walking-max-time:", "(0, 1e6]"]),
    ("sweep", ["no_such_study"], ["argument study:", "manipulator, humanoid, walking"]),
    ("sweep", ["manipulator", "manipulator"], ["argument study:", "each study once"]),
    # bindings.walk
    ("walk", ["--gain", "nan"], ["argument --gain:", "[0, 1e6]"]),
    ("walk", ["--gain", "-1"], ["argument --gain:", "[0, 1e6]"]),
    ("walk", ["--kx", "inf"], ["argument --kx:", "finite"]),
    ("walk", ["--ky", "nan"], ["argument --ky:", "finite"]),
    ("walk", ["--max-time", "nan"], ["argument --max-time:", "(0, 1e6]"]),
    ("walk", ["--max-time", "-3"], ["argument --max-time:", "(0, 1e6]"]),
    ("walk", ["--steps", "0"], ["argument --steps:", "[1, 100000]"]),
    ("walk", ["--steps", "10000000"], ["argument --steps:", "[1, 100000]"]),
    ("walk", ["--steps", "2.5"], ["argument --steps:", "integer"]),
    ("walk", ["--record-every", "0"], ["argument --record-every:", ">= 1"]),
    ("walk", ["--drmsi-every", "-1"], ["argument --drmsi-every:", ">= 0"]),
    ("walk", ["--dt-control", "1e-300"], ["argument --dt-control:", "[1e-6, 1]"]),
    ("walk", ["--mu", "inf"], ["argument --mu:", "[0, inf)"]),
    ("walk", ["--mu", "-0.1"], ["argument --mu:", "[0, inf)"]),
    ("walk", ["--erp", "1"], ["argument --erp:", "[0, 1)"]),
    ("walk", ["--period", "0"], ["argument --period:", "(0, inf)"]),
    ("walk", ["--k-ankle", "-1"], ["argument --k-ankle:", "[0, inf)"]),
    ("walk", ["--amp-f5", "nan"], ["argument --amp-f5:", "finite"]),
    ("walk", ["--substeps", "0"], ["argument --substeps:", "[1, 10000]"]),
    ("walk", ["--head-z", "inf"], ["argument --head-z:", "finite"]),
    ("walk", ["--crouch", "nan"], ["argument --crouch:", "[-3.14159, 3.14159]"]),
    ("walk", ["--knee-f", "4"], ["argument --knee-f:", "[-3.14159, 3.14159]"]),
    ("walk", ["--lean-rate", "11"], ["argument --lean-rate:", "[-10, 10]"]),
    ("walk", ["--toe-min", "0.6"], ["argument --toe-min:", "0.5)"]),
    ("walk", ["--from-search", "/nonexistent/best.json"], ["argument --from-search:", "cannot read"]),
    # bindings.walk_search
    ("search", ["--trials", "-1"], ["argument --trials:", "[0, 1000000]"]),
    ("search", ["--trials", "0"], ["argument --trials:", "without --start"]),
    ("search", ["--refine", "nan"], ["argument --refine:", "integer"]),
    ("search", ["--seed", "-1"], ["argument --seed:", ">= 0"]),
    ("search", ["--duration", "nan"], ["argument --duration:", "(0, 3600]"]),
    ("search", ["--duration", "0"], ["argument --duration:", "(0, 3600]"]),
    ("search", ["--gains", "1100", "1100"], ["argument --gains:", "twice"]),
    ("search", ["--gains", "inf"], ["argument --gains:", "[0, 1e6]"]),
    ("search", ["--workers", "0"], ["argument --workers:", "[1, 256]"]),
    ("search", ["--ablate", "--steps", "0"], ["argument --steps:", "[1, 100000]"]),
    ("search", ["--start", "/nonexistent/best.json"], ["argument --start:", "cannot read"]),
]


@pytest.mark.parametrize("which,argv,words", BAD, ids=[f"{w}:{' '.join(a)}" for w, a, _ in BAD])
def test_a_bad_option_is_one_line_naming_it(which, argv, words, tmp_path, capsys, tripwire):
    rc, out, err = call(which, argv + ["--out", str(tmp_path / "out")], capsys)
    line = one_line(err)
    assert rc == 2, (rc, err)
    assert line.startswith(f"{PROGS[which]}: error: "), line
    for w in words:
        assert w in line, (w, line)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def _out_cases(which: str, tmp: Path) -> list:
    """(arguments, words of the message): output folders no run can write or replace"""
    a_file = tmp / "a_file"
    a_file.write_text("x")
    foreign = tmp / "notes"
    (foreign / "manipulator").mkdir(parents=True)
    (foreign / "mine.txt").write_text("not a run's")
    (foreign / "manipulator" / "mine.txt").write_text("not a run's")
    cases = [(a_file / "sub", "is a file, not a folder"), (Path("/proc/x"), "cannot write /proc/x")]
    if which == "sweep":  # the sweep replaces OUT/<study>
        (tmp / "o").mkdir()
        (tmp / "o" / "manipulator").write_text("x")
        cases += [(a_file, "is a file, not a folder"), (tmp / "o", "manipulator exists and is not a folder"),
                  (foreign, "not a previous output of python -m bindings.sweep manipulator (e.g. 'mine.txt'")]
        return [(["manipulator", "--out", str(o)], w) for o, w in cases]
    cases += [(a_file, "exists and is not a folder"),
              (foreign, "(e.g. 'manipulator'; no .drm-run.json): not replacing")]
    return [(["--out", str(o)], w) for o, w in cases]


@pytest.mark.parametrize("which", ["sweep", "walk", "search"])
def test_an_unusable_out_is_refused_before_any_work(which, tmp_path, capsys, tripwire):
    for argv, words in _out_cases(which, tmp_path):
        before = snapshot(tmp_path)
        rc, _, err = call(which, argv, capsys)
        line = one_line(err)
        assert rc == 2 and line.startswith(f"{PROGS[which]}: error: argument --out: "), (argv, err)
        assert words in line, (words, line)
        assert snapshot(tmp_path) == before and not leftovers(tmp_path)


@pytest.mark.parametrize("which", ["walk", "search"])
def test_the_current_folder_is_not_an_out(which, tmp_path, capsys, monkeypatch, tripwire):
    """a run replaces its folder as a whole: never the one the user stands in"""
    monkeypatch.chdir(tmp_path)
    rc, _, err = call(which, ["--out", "."], capsys)
    assert rc == 2 and "argument --out: . is the current folder" in one_line(err)


def test_a_full_disk_is_found_before_the_simulation(tmp_path, capsys, monkeypatch, tripwire):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(_io.os, "fsync", full)
    rc, _, err = call("walk", ["--out", str(tmp_path / "w")], capsys)
    assert rc == 2 and "argument --out: cannot write" in one_line(err) and "No space left" in err


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_parent_is_refused(tmp_path, capsys, tripwire):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        rc, _, err = call("sweep", ["manipulator", "--out", str(ro)], capsys)
    finally:
        ro.chmod(0o755)
    assert rc == 2 and "argument --out: cannot write" in one_line(err) and "Permission denied" in err


def test_no_traceback_reaches_the_terminal(tmp_path):
    """through a real process: the message is stderr's only line"""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-m", "bindings.sweep", "manipulator", "--step", "nan", "--out",
                        str(tmp_path)], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr == ("python -m bindings.sweep: error: argument --step: must be a finite number in (0, 360], "
                        "got 'nan'\n")


# -- a task whose measure is identically zero: a warning saying why, the run goes on -----------------
# (decided: warn, not refuse: the maps of a degenerate task are a correct result, and the run says
# that they hold no peak, in the warning, on stdout and in summary.json)
@pytest.mark.parametrize("argv,why,draw", [
    (["--link", "tip4", "--hand", "tip4"],
     "--hand tip4 equals --link tip4 and --task-rows xy are among --hand-rows xy: the measured task is in the prior "
     "task's range, DRMM and RMM are identically 0", True),  # the figures of a zero map: drawn once, here
    (["--task-rows", "z"], "--task-rows z: the row z of tip2's Jacobian is 0 at every posture", False),
    (["--link", "tip4", "--task-rows", "wz", "--hand-rows", "wz"], "the measured task is in the prior task's range",
     False),
    (["--link", "tip3", "--task-rows", "x", "--hand", "tip3", "--hand-rows", "xyz"],
     "--hand tip3 equals --link tip3 and --task-rows x are among --hand-rows xyz", False),
])
def test_an_identically_zero_measure_is_said(argv, why, draw, tmp_path, capsys, monkeypatch):
    if not draw:
        monkeypatch.setattr(manipulator.figures, "draw", lambda *a, **k: [])
    rc, out, err = call("sweep", ["manipulator", "--step", "30", "--quiet", "--out", str(tmp_path)] + argv, capsys)
    line = one_line(err)
    assert rc == 0 and line.startswith("python -m bindings.sweep: warning: ") and why in line, line
    assert "DRMM is 0 at every posture of the grid: no peak" in out and "(value 0)" not in out
    s = json.loads((tmp_path / "manipulator" / "summary.json").read_text())
    assert s["drmm_peak_deg"] is None and s["rmm_peak_deg"] is None and s["warnings"] == [line.split("warning: ")[1]]


def test_a_nonzero_measure_has_no_warning(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(manipulator.figures, "draw", lambda *a, **k: [])
    rc, out, err = call("sweep", ["manipulator", "--step", "30", "--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 0 and err == "" and "DRMM peak at" in out
    assert json.loads((tmp_path / "manipulator" / "summary.json").read_text())["warnings"] == []


# -- 2. one run, one folder ---------------------------------------------------------------------------
def test_manipulator_interrupted_keeps_the_old_folder_and_a_rerun_replaces_it(tmp_path, capsys, monkeypatch):
    d = tmp_path / "manipulator"
    assert call("sweep", ["manipulator", "--step", "30", "--quiet", "--out", str(tmp_path)], capsys)[0] == 0
    (d / "stale.png").write_bytes(b"from an older run")
    before = snapshot(tmp_path)
    real = manipulator.figures.draw

    def interrupted(out_dir, *a, **k):
        real(out_dir, *a, **k)  # grid.csv and the figures of the new run are written, summary.json is not
        assert (out_dir / "grid.csv").exists() and out_dir != d
        raise KeyboardInterrupt
    monkeypatch.setattr(manipulator.figures, "draw", interrupted)
    rc, _, err = call("sweep", ["manipulator", "--step", "45", "--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 130
    assert one_line(err) == (f"python -m bindings.sweep: interrupted: nothing written to {d} (the previous "
                             "contents, if any, are intact)")
    assert snapshot(tmp_path) == before and not leftovers(tmp_path)
    monkeypatch.setattr(manipulator.figures, "draw", real)
    assert call("sweep", ["manipulator", "--step", "45", "--quiet", "--out", str(tmp_path)], capsys)[0] == 0
    files = {p.name for p in d.iterdir()}
    assert files == {"grid.csv", "summary.json", "maps.png", "peaks.png", _io.MARKER}  # stale.png is gone
    s = json.loads((d / "summary.json").read_text())
    assert s["step_deg"] == 45 and s["grid_points_per_axis"] == 3
    marker = json.loads((d / _io.MARKER).read_text())
    assert marker["kind"] == "python -m bindings.sweep manipulator" and set(marker["files"]) == files - {_io.MARKER}
    assert not leftovers(tmp_path)


def test_a_full_disk_mid_run_keeps_the_old_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(manipulator.figures, "draw", lambda *a, **k: [])
    assert call("sweep", ["manipulator", "--step", "30", "--quiet", "--out", str(tmp_path)], capsys)[0] == 0
    before = snapshot(tmp_path)

    def full(path, obj):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    monkeypatch.setattr(_io, "write_json", full)
    rc, _, err = call("sweep", ["manipulator", "--step", "45", "--quiet", "--out", str(tmp_path)], capsys)
    line = one_line(err)
    assert rc == 2 and f"cannot write {tmp_path / 'manipulator'}: No space left on device" in line
    assert "nothing written there" in line
    assert snapshot(tmp_path) == before and not leftovers(tmp_path)


def test_humanoid_interrupted_keeps_the_old_folder(tmp_path, capsys, monkeypatch):
    """the humanoid study writes a figure per posture as it goes: a Ctrl-C after the first one"""
    old = tmp_path / "humanoid"
    old.mkdir()
    (old / "summary.json").write_text("{}")  # a previous run's (before the folder marker)
    (old / "posture_upright.png").write_bytes(b"png")
    before = snapshot(tmp_path)

    def draw(path, *a, **k):
        path.write_bytes(b"new")
        raise KeyboardInterrupt
    monkeypatch.setattr(humanoid.figures, "draw_posture", draw)
    rc, _, err = call("sweep", ["humanoid", "--humanoid-postures", "crouched", "--humanoid-crouch-steps", "2",
                                "--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 130 and "interrupted: nothing written to" in one_line(err)
    assert snapshot(tmp_path) == before and not leftovers(tmp_path)


WALKING = ["walking", "--quiet", "--walking-steps", "2", "--walking-no-figures", "--walking-max-time", "3"]


def test_walking_interrupted_keeps_the_old_folder_and_its_gain_folders(tmp_path, capsys, monkeypatch):
    real_run = gait.run
    monkeypatch.setattr(walk, "run", lambda **kw: real_run(**dict(kw, drmsi_every=0)))  # fast: no DRMSI
    assert call("sweep", WALKING + ["--walking-gains", "1100", "--out", str(tmp_path)], capsys)[0] == 0
    d = tmp_path / "walking"
    assert {p.name for p in d.iterdir()} == {"gain_1100", "comparison.json", "comparison.md", _io.MARKER}
    before = snapshot(tmp_path)
    real_write = walk_figs.write_run
    seen = []

    def write_then_interrupt(out, res, **kw):
        seen.append(real_write(out, res, **kw))  # gain_950/ is complete inside the new run's folder
        if len(seen) == 2:
            raise KeyboardInterrupt
    monkeypatch.setattr(walking, "write_run", write_then_interrupt)
    rc, _, err = call("sweep", WALKING + ["--walking-gains", "950", "900", "--out", str(tmp_path)], capsys)
    assert rc == 130 and f"interrupted: nothing written to {d}" in one_line(err)
    assert len(seen) == 2 and snapshot(tmp_path) == before and not leftovers(tmp_path)
    # a complete re-run: no gain folder of the old run survives
    monkeypatch.setattr(walking, "write_run", real_write)
    assert call("sweep", WALKING + ["--walking-gains", "950", "--out", str(tmp_path)], capsys)[0] == 0
    assert {p.name for p in d.iterdir()} == {"gain_950", "comparison.json", "comparison.md", _io.MARKER}
    assert json.loads((d / "gain_950" / "summary.json").read_text())["kp"][2] == 950
    assert json.loads((d / "comparison.json").read_text())["gains"] == [950.0]
    assert not leftovers(tmp_path)


def test_walk_interrupted_keeps_the_old_folder_and_a_rerun_replaces_it(tmp_path, capsys, monkeypatch):
    out = tmp_path / "w"
    assert call("walk", FAST_WALK + ["--out", str(out)], capsys)[0] == 0
    (out / "fig11_states.png").write_bytes(b"a figure of an older run")
    before = snapshot(tmp_path)
    real = _io.atomic_write

    def interrupt_at_the_trajectory(path, write):
        if Path(path).name == "trajectory.npz":  # summary.json of the new run is written by now
            assert (Path(path).parent / "summary.json").exists()
            raise KeyboardInterrupt
        return real(path, write)
    monkeypatch.setattr(_io, "atomic_write", interrupt_at_the_trajectory)
    rc, _, err = call("walk", FAST_WALK + ["--gain", "950", "--out", str(out)], capsys)
    assert rc == 130
    assert one_line(err) == (f"python -m bindings.walk: interrupted: nothing written to {out} (the previous "
                             "contents, if any, are intact)")
    assert snapshot(tmp_path) == before and not leftovers(tmp_path)
    monkeypatch.setattr(_io, "atomic_write", real)
    rc, stdout, _ = call("walk", FAST_WALK + ["--gain", "950", "--out", str(out)], capsys)
    assert rc == 0 and f"wrote 2 files under {out}" in stdout
    assert {p.name for p in out.iterdir()} == {"summary.json", "trajectory.npz", _io.MARKER}
    assert json.loads((out / "summary.json").read_text())["kp"][2] == 950


def test_walk_interrupted_during_the_simulation(tmp_path, capsys, monkeypatch):
    def interrupted(**kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(walk, "run", interrupted)
    rc, _, err = call("walk", FAST_WALK + ["--out", str(tmp_path / "w")], capsys)
    assert rc == 130 and "interrupted: nothing written to" in one_line(err)
    assert not (tmp_path / "w").exists() and not leftovers(tmp_path)


def test_walk_refuses_a_folder_of_another_kind_of_run(tmp_path, capsys):
    """a walk never replaces a search's folder (hours of trials)"""
    d = tmp_path / "s"
    d.mkdir()
    (d / "search.csv").write_text("trial\n")
    _io.write_json(d / _io.MARKER, {"kind": search_lib.SEARCH_KIND})
    before = snapshot(tmp_path)
    rc, _, err = call("walk", FAST_WALK + ["--out", str(d)], capsys)
    assert rc == 2 and "another kind of run (python -m bindings.walk_search)" in one_line(err)
    assert snapshot(tmp_path) == before


def test_a_killed_runs_temporary_folder_is_removed(tmp_path, capsys):
    stale = tmp_path / ".w.tmp-999999999-dead"  # no such process
    stale.mkdir()
    (stale / "summary.json").write_text("{}")
    mine = tmp_path / f".w.tmp-{os.getpid()}-alive"  # a running process's (this one's): kept
    mine.mkdir()
    assert call("walk", FAST_WALK + ["--out", str(tmp_path / "w")], capsys)[0] == 0
    assert not stale.exists() and mine.exists()


SEARCH = ["--trials", "1", "--refine", "0", "--duration", "0.3", "--gains", "1100", "--workers", "1",
          "--no-progress"]


def test_walk_search_interrupted_keeps_the_old_folder_and_a_rerun_replaces_it(tmp_path, capsys, monkeypatch):
    out = tmp_path / "s"
    assert call("search", SEARCH + ["--out", str(out)], capsys)[0] == 0
    assert {p.name for p in out.iterdir()} == {"search.csv", "search.md", "best.json", _io.MARKER}
    (out / "extra.md").write_text("stale")
    before = snapshot(tmp_path)
    real = _io.write_json

    def interrupt_at_best(path, obj):
        if Path(path).name == "best.json":
            raise KeyboardInterrupt
        return real(path, obj)
    monkeypatch.setattr(_io, "write_json", interrupt_at_best)
    rc, _, err = call("search", SEARCH + ["--seed", "2", "--out", str(out)], capsys)
    assert rc == 130 and f"interrupted: nothing written to {out}" in one_line(err)
    assert snapshot(tmp_path) == before and not leftovers(tmp_path)
    monkeypatch.setattr(_io, "write_json", real)
    assert call("search", SEARCH + ["--seed", "2", "--out", str(out)], capsys)[0] == 0
    assert {p.name for p in out.iterdir()} == {"search.csv", "search.md", "best.json", _io.MARKER}
    assert json.loads((out / "best.json").read_text())["meta"]["seed"] == 2


def test_ctrl_c_in_a_real_process_is_one_line_and_exit_130(tmp_path):
    """SIGINT while bindings.walk simulates: one line, no traceback, the old folder intact"""
    out = tmp_path / "w"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}')
    before = snapshot(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-m", "bindings.walk", "--out", str(out), "--steps", "100000",
                          "--max-time", "100000", "--drmsi-every", "0", "--no-figures"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=tmp_path,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        seen = b""
        while b"step" not in seen:  # the progress bar: the simulation runs
            chunk = p.stderr.read1(4096)
            assert chunk, seen
            seen += chunk
        p.send_signal(signal.SIGINT)
        _, rest = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    err = (seen + rest).decode()
    assert p.returncode == 130 and "Traceback" not in err, err
    assert err.rstrip().splitlines()[-1].endswith(f"python -m bindings.walk: interrupted: nothing written to {out} "
                                                  "(the previous contents, if any, are intact)")
    assert snapshot(tmp_path) == before and not leftovers(tmp_path)


def test_a_missing_study_module_is_an_error_not_a_skip(monkeypatch, capsys):
    """An installation that lost a study (as the wheel once lost bindings.sweep's modules) fails
    with one line instead of running the other studies and exiting 0."""
    from bindings.sweep import __main__ as sweep
    monkeypatch.setattr(sweep, "STUDIES", sweep.STUDIES + ("no_such_study",))
    rc = sweep.main(["--help"])
    err = capsys.readouterr().err
    assert rc == 2 and "bindings.sweep.no_such_study" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_a_c_error_in_a_study_is_one_line(tmp_path, capsys, monkeypatch):
    """A C status other than DRM_OK raised while a study runs (DrmError, not a ValueError) is one
    line and exit 2, the previous folder kept, like any other failure of a run."""
    from bindings import DrmError

    def fails(*a, **k):
        raise DrmError(-3, "drm_svd")
    monkeypatch.setattr(manipulator.figures, "draw", fails)
    rc, _, err = call("sweep", ["manipulator", "--step", "45", "--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 2 and "drm_svd" in one_line(err)
    assert not leftovers(tmp_path) and not (tmp_path / "manipulator").exists()

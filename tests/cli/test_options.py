"""bindings/cli/options.py and the --out check of bindings/cli/output.py, through the three command
lines (python -m bindings.sweep, python -m bindings.walk, python -m bindings.walk_search): every bad
option, and every unusable output folder, is refused before any work: one line on stderr in
argparse's format (``prog: error: argument --opt: ...``) naming the option and what it allows, exit
status 2, no traceback. The heavy steps are replaced by a tripwire, so a case that reaches them
fails."""
from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bindings.cli import output as _io
from support import ROOT
from support.cli import PROGS, call, leftovers, one_line, snapshot
from support.cli import tripwire  # noqa: F401 -- a fixture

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
    ("walk", ["--settings", "paper_closest", "--from-search", "/nonexistent/best.json"],
     ["argument --settings:", "not with --from-search"]),
    ("walk", ["--settings", "paper"], ["argument --settings:", "invalid choice"]),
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
    ("search", ["--objective", "stride"], ["argument --objective:", "invalid choice"]),
    ("search", ["--limits", "/nonexistent"], ["argument --limits:", "cannot read"]),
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


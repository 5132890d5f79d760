"""bindings/cli/output.py: one run, one folder, through the three command lines (python -m
bindings.sweep, bindings.walk, bindings.walk_search). A run writes a temporary sibling and renames
it into place when complete. An interrupted run (Ctrl-C, a full disk) leaves the previous folder
byte-identical and no temporary folder; a completed re-run leaves no file of the old run. And a
run's other failures (Ctrl-C in a real process, a study module missing, a C error) are one line.
(The refusals of bad options and output folders: tests/cli/test_options.py.)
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

from bindings import walk
from bindings.cli import output as _io
from bindings.figures import walk as walk_figs
from bindings.humanoid import gait
from bindings.humanoid import search as search_lib
from bindings.sweep import humanoid, manipulator, walking
from support import ROOT
from support.cli import FAST_WALK, call, leftovers, one_line, snapshot


# -- 2. one run, one folder ---------------------------------------------------------------------------
@pytest.mark.slow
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
    # the 6dof model's walks and the settings closest to the paper beside the 4dof model's defaults
    # (bindings/sweep/walking.py)
    both = {"comparison.json", "comparison.md", "6dof", "paper_closest", "paper.md", "paper.json", _io.MARKER}
    assert {p.name for p in d.iterdir()} == {"gain_1100"} | both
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
    assert {p.name for p in d.iterdir()} == {"gain_950"} | both
    assert {p.name for p in (d / "6dof").iterdir()} == {"gain_950", "comparison.json", "comparison.md"}
    assert {p.name for p in (d / "paper_closest").iterdir()} == {"gain_950", "comparison.json", "comparison.md"}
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


# -- one writer a folder: locked() ------------------------------------------------------------------
def test_a_second_lock_is_refused_naming_the_holder_and_a_dead_holders_is_taken_over(tmp_path):
    d = tmp_path / "study"
    with _io.locked(d):
        with pytest.raises(_io.OutputError, match=rf"being written by another run \(pid {os.getpid()},"):
            with _io.locked(d):
                pass
    assert not _io.lock_path(d).exists()  # removed by its holder on the way out
    # a holder killed with SIGKILL: its file stays, the OS has released the lock, the next run takes it
    p = subprocess.Popen([sys.executable, "-c", "import sys, time; from bindings.cli import output as o\n"
                          f"with o.locked({str(d)!r}):\n    print('held', flush=True); time.sleep(120)"],
                         stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        with pytest.raises(_io.OutputError, match=rf"\(pid {p.pid},"):
            with _io.locked(d):
                pass
        p.send_signal(signal.SIGKILL)
        p.wait(30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(30)
    assert _io.lock_path(d).exists()
    with _io.locked(d) as path:
        assert path.read_text().strip() == str(os.getpid())

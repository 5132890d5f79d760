"""python -m bindings.sweep manipulator (bindings/sweep/manipulator.py): a task whose measure is
identically zero is a warning saying why, and the run goes on; a nonzero one has none."""
from __future__ import annotations

import json

import pytest

from bindings.sweep import manipulator
from support.cli import call, one_line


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



@pytest.mark.parametrize("lo,hi,step", [(0.0, 180.0, 1.0), (0.0, 1e-10, 1e-11), (0.0, 1e-300, 1e-301),
                                        (100.0, 100.0000000001, 1e-11), (-360.0, 360.0, 7.0)])
def test_the_axis_has_the_points_the_validation_counted(lo, hi, step):
    """a range narrower than any absolute tolerance still has the points axis_count promised, but
    for the rounding of the last one (an empty axis was an IndexError once the run had started;
    validate() counts the axis itself when it is small)"""
    axis = manipulator.grid_axis(lo, hi, step)
    assert len(axis) > 0 and abs(len(axis) - manipulator.axis_count(lo, hi, step)) <= 1
    assert axis[0] > lo and axis[-1] < hi

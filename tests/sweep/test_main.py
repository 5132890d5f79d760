"""python -m bindings.sweep (bindings/sweep/__main__.py): every option of every study given an
extreme value (0, negative, 1e-300, 1e300, nan, inf, a huge integer) is refused in one line naming
the option, exit status 2, never a traceback; the heavy steps are a tripwire."""
from __future__ import annotations

import pytest

from support.cli import PROGS, call, one_line
from support.cli import tripwire  # noqa: F401 -- a fixture

EXTREMES = ("0", "-1", "-1e-300", "1e-300", "1e-11", "1e300", "nan", "inf", "-inf", "99999999999999999999999")
ROBOT = ["robot", "--model", "MODEL", "--hand", "a", "--link", "b"]  # the options are judged before the model
# option -> (the arguments before it, the values among EXTREMES that it accepts)
OPTIONS = {
    "--step": (["manipulator"], ()),
    "--max-memory": (["manipulator"], ()),
    "--rtol": (["manipulator"], ("0", "1e-300", "1e-11")),
    "--chunk": (["manipulator"], ()),
    "--workers": (["manipulator"], ("0",)),
    "--humanoid-rtol": (["humanoid"], ("0", "1e-300", "1e-11")),
    "--humanoid-crouch-steps": (["humanoid"], ()),
    "--walking-gains": (["walking"], ("0", "1e-300", "1e-11")),
    "--walking-steps": (["walking"], ()),
    "--walking-max-time": (["walking"], ("1e-300", "1e-11")),
    "--samples": (ROBOT, ()),
    "--climb-steps": (ROBOT, ()),
}
CASES = [(before, opt, v) for opt, (before, ok) in OPTIONS.items() for v in EXTREMES if v not in ok]
# values that combine with another option, or live inside one (a grid's range)
CASES += [
    (["manipulator", "--range", "0", "180"], "--step", "1e-300"),  # was an OverflowError
    (["manipulator", "--range", "-360", "360", "--max-memory", "1e4"], "--step", "1e-300"),
    (["manipulator", "--range", "0", "1e-10"], "--step", "1e-10"),
    (["walking"], "--grid", "gain=0:1e300:1e-300"),  # was an OverflowError
    (["walking"], "--grid", "gain=0:1:1e-300"),
    (["walking"], "--grid", "gain=nan:1:1"),
    (["walking"], "--grid", "gain=0:inf:1"),
    (["walking"], "--grid", "gain=1e300"),
    (["walking"], "--grid", "gain=-1"),
    (["walking"], "--grid", "gain=0:1:0"),
    (["walking"], "--grid", "substeps=inf"),  # was an OverflowError
    (["walking"], "--grid", "substeps=nan"),  # was a ValueError
    (["walking"], "--grid", "substeps=99999999999999999999999"),
    (["walking"], "--grid", "limits=inf"),
    (["manipulator"], "--scheduler", "tcp://127.0.0.1:99999"),  # was accepted, then an error of Dask's
    (["manipulator"], "--scheduler", "tcp://127.0.0.1:0"),
]
CASES += [(["manipulator", "--scheduler", "tcp://127.0.0.1:1"], "--connect-timeout", v) for v in EXTREMES
          if v not in ("1e-300", "1e-11")]
CASES += [(["manipulator"], "--connect-timeout", "2")]  # without --scheduler: it would be ignored
for lo, hi in (("nan", "180"), ("0", "inf"), ("1e300", "180"), ("0", "-1e300"), ("0", "0"), ("-inf", "0")):
    CASES.append((["manipulator"], "--range", f"{lo} {hi}"))


@pytest.mark.parametrize("before,opt,value", CASES, ids=[f"{' '.join(b[:1])} {o} {v}" for b, o, v in CASES])
def test_an_extreme_value_is_one_line_naming_its_option(before, opt, value, tmp_path, capsys, tripwire):
    before = [str(tmp_path) if a == "MODEL" else a for a in before]
    rc, _out, err = call("sweep", before + [opt, *value.split(" ")] + ["--out", str(tmp_path / "out"), "--quiet"],
                         capsys)
    assert "Traceback" not in err, err
    line = one_line(err)
    assert rc == 2, (rc, err)
    assert line.startswith(f"{PROGS['sweep']}: error: argument --") and opt in line, line


@pytest.mark.parametrize("port", ["0", "65536", "99999"])
def test_a_port_outside_the_range_is_refused_at_parsing(port, tmp_path, capsys, tripwire):
    """not handed to Dask to fail on, later and in its words"""
    rc, _out, err = call("sweep", ["manipulator", "--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(tmp_path)],
                         capsys)
    line = one_line(err)
    assert rc == 2 and line.startswith(f"{PROGS['sweep']}: error: argument --scheduler: the port must be in 1..65535")

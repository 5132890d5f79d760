"""What every command line of the project shares (bindings.sweep, bindings.walk,
bindings.walk_search): a parser whose errors are one line, the ``type=`` validators of its numeric
options, and the end of a run (an error, a Ctrl-C) said in one line.

A bad option is refused by argparse before any work, in argparse's own format and with exit
status 2, without the usage block:

    python -m bindings.sweep: error: argument --step: must be a finite number in (0, 360], got 'nan'
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

EXIT_USAGE = 2        # a bad option, an unusable output folder, an input the run refuses
EXIT_INVARIANT = 3    # a simulation whose physical invariants fail (bindings.walk, the walking study)
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT, what a shell reports)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr, ``prog: error: message`` (argparse's
    format, without the usage block: ``--help`` has it), and exit status 2."""

    # argparse takes "-1e-9", "-inf" or "-nan" for an option (its pattern knows only -1 and -.5): they
    # are numbers, for the validators to judge ("--rtol -1e-9" is refused as negative, not as "expected
    # one argument"); so is a comma-separated list of numbers that starts with a negative one
    # ("--posture -0.5,1.2,0"); no option of these CLIs looks like a number
    _NUM = r"(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf|infinity|nan"
    NEGATIVE_NUMBER = re.compile(rf"^-({_NUM})(,\s*[-+]?({_NUM}))*$", re.IGNORECASE)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = self.NEGATIVE_NUMBER

    def error(self, message):  # noqa: D401 - argparse's name
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


class OptionError(ValueError):
    """A combination of options refused after parsing (an empty grid, a gain given twice...):
    ``str()`` is argparse's ``argument OPTION: message``."""

    def __init__(self, option: str, message: str):
        self.option = option
        super().__init__(f"argument {option}: {message}")


def num(x: float) -> str:
    """1e6 -> '1e6', 0.5 -> '0.5', -inf -> '-inf'"""
    return f"{x:g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def interval(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> str:
    """'[0, 1)', '(0, inf)', ... as said in messages"""
    left = "(" if lo_open or lo == -math.inf else "["
    right = ")" if hi_open or hi == math.inf else "]"
    return f"{left}{num(lo)}, {num(hi)}{right}"


def finite_float(lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False):
    """An argparse ``type=``: a finite float in [lo, hi] (an end open if said): NaN, +-inf and
    numbers outside are refused naming the range."""
    where = "a finite number" if lo == -math.inf and hi == math.inf else \
        f"a finite number in {interval(lo, hi, lo_open, hi_open)}"

    def conv(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {where}, got {text!r}") from None
        ok = math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)
        if not ok:
            raise argparse.ArgumentTypeError(f"must be {where}, got {text!r}")
        return x
    conv.__name__ = "finite_float"
    return conv


def integer(lo: int | None = None, hi: int | None = None):
    """An argparse ``type=``: an integer in [lo, hi] (None: no bound)."""
    if lo is not None and hi is not None:
        where = f"an integer in [{lo}, {hi}]"
    elif lo is not None:
        where = f"an integer >= {lo}"
    elif hi is not None:
        where = f"an integer <= {hi}"
    else:
        where = "an integer"

    def conv(text: str) -> int:
        try:
            n = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {where}, got {text!r}") from None
        if (lo is not None and n < lo) or (hi is not None and n > hi):
            raise argparse.ArgumentTypeError(f"must be {where}, got {text!r}")
        return n
    conv.__name__ = "integer"
    return conv


ROW_NAMES = ("x", "y", "z", "wx", "wy", "wz")


def task_rows(text: str) -> str:
    """An argparse ``type=``: rows of a point's 6-row Jacobian as bindings.core takes them in a
    string: one of x y z wx wy wz, or letters of x y z each at most once (``xy``, ``xyz``)."""
    if text in ROW_NAMES:
        return text
    if not text or any(c not in "xyz" for c in text):
        raise argparse.ArgumentTypeError(f"unknown rows {text!r}: use one of x y z wx wy wz, or x, y, z together "
                                         "(e.g. xy)")
    for c in text:
        if text.count(c) > 1:
            raise argparse.ArgumentTypeError(f"row {c!r} twice in {text!r}: each row once")
    return text


def rows_list(rows: str) -> list[str]:
    """'xyz' -> ['x', 'y', 'z'], 'wx' -> ['wx']: the rows as bindings.core names them."""
    out, i = [], 0
    while i < len(rows):
        n = 2 if rows[i] == "w" else 1
        out.append(rows[i:i + n])
        i += n
    return out


def unique(option: str, values, what: str = "value", key=num, why: str = "") -> None:
    """OptionError if two of ``values`` are the same (compared as ``key`` shows them)."""
    seen = {}
    for v in values:
        k = key(v)
        if k in seen:
            raise OptionError(option, f"{k} is given twice: each {what} once{why}")
        seen[k] = v


def count(n: float) -> str:
    """1234567 -> '1 234 567'"""
    return f"{int(n):,}".replace(",", " ")


def size(nbytes: float) -> str:
    for unit, s in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= s:
            return f"{nbytes / s:.3g} {unit}"
    return f"{nbytes:.0f} B"


def fail(prog: str, message: str) -> int:
    """One line on stderr, exit status 2: an error met once the run has started."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return EXIT_USAGE


def warn(prog: str, message: str) -> None:
    print(f"{prog}: warning: {message}", file=sys.stderr)


def interrupted(prog: str, folders, committed=()) -> int:
    """Ctrl-C: one line saying which output folders were left as they were (``folders`` but
    ``committed``), exit status 130."""
    left = [str(f) for f in folders if f not in committed]
    done = ", ".join(str(f) for f in committed)
    if left:
        msg = f"interrupted: nothing written to {', '.join(left)} (the previous contents, if any, are intact)"
        msg += f"; written before the interruption: {done}" if done else ""
    else:
        msg = f"interrupted after writing {done}"
    print(f"{prog}: {msg}", file=sys.stderr)
    return EXIT_INTERRUPTED


def write_error(prog: str, folder: Path, exc: OSError) -> int:
    """An output that could not be written (a full disk, a folder removed under the run)."""
    what = exc.strerror or str(exc)
    where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
    return fail(prog, f"cannot write {folder}: {what}{where}; nothing written there "
                      "(the previous contents, if any, are intact)")


def run_failure(prog: str, exc: BaseException, folder: Path, started, done=(), label: str = "") -> int:
    """The one line and exit status for an exception that ended a run writing ``folder`` (begun at
    ``started``, bindings.cli.output.mark(); ``done``: folders the run completed before): Ctrl-C 130, the
    folder changed under the run or an unwritable output 2, any other ValueError 2 (its message,
    after ``label``), a C status (DrmError) 2. Anything else is re-raised: it is a bug, not a
    user's error."""
    from ..core import DrmError
    from . import output
    if isinstance(exc, KeyboardInterrupt):
        return interrupted(prog, [folder], list(done) + ([folder] if output.committed(folder, started) else []))
    if isinstance(exc, output.OutputError):
        return fail(prog, f"argument --out: {exc}")
    if isinstance(exc, OSError):
        return write_error(prog, folder, exc)
    if isinstance(exc, (ValueError, DrmError)):
        return fail(prog, f"{label}{exc}")
    raise exc


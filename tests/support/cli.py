"""The command lines' shared test helpers: each CLI's main(argv) called in-process, the one-line
check of a refusal, a folder's snapshot, a run's leftovers, and the tripwire on the heavy steps."""
from __future__ import annotations

from pathlib import Path

import pytest

from bindings import walk, walk_search
from bindings.sweep import __main__ as sweep
from bindings.sweep import humanoid, manipulator, walking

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



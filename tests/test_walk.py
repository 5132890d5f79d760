"""bindings/walk.py (python -m bindings.walk): a short walk writes its files and reports the
invariants; a run whose invariant fails exits 3. (Its refusals: tests/cli/test_options.py; its
one-folder promise: tests/cli/test_output.py.)"""
from __future__ import annotations

import numpy as np
import pytest

walk = pytest.importorskip("bindings.humanoid.walker")
from bindings import walk as walk_cli  # noqa: E402

NV = walk.NV


def test_walk_cli_writes_its_files_and_reports_the_invariants(tmp_path, capsys):
    rc = walk_cli.main(["--steps", "4", "--out", str(tmp_path), "--no-figures", "--no-progress", "--drmsi-every", "20"])
    out = capsys.readouterr().out
    assert rc == 0 and "invariants: all met" in out
    import json
    s = json.loads((tmp_path / "summary.json").read_text())
    for k in ("steps", "fell", "stride_m", "speed_kmh", "step_time_s", "limit_cycle_step", "contact_states",
              "invariants", "double_support_fraction", "drmsi_mean"):
        assert k in s, k
    tr = np.load(tmp_path / "trajectory.npz")
    for k in ("t", "q", "qd", "phase", "ds", "force", "head", "neck", "points", "drmsi"):
        assert k in tr, k
    assert tr["q"].shape == (len(tr["t"]), NV)


def test_walk_cli_exits_3_when_an_invariant_fails(tmp_path, capsys):
    rc = walk_cli.main(["--steps", "2", "--max-time", "3", "--out", str(tmp_path), "--no-figures", "--no-progress",
                    "--drmsi-every", "0", "--fault", "no_swing_floor"])
    assert rc == 3 and "FAILED: floor_min_z_m" in capsys.readouterr().out

"""bench/profile_kernels.py on the 4-link arm: one row per kernel kind, counts that add up (a
kernel's callee instructions are part of its instructions, its machine code is found), and the
per-point kernels summed. Skipped without valgrind."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None,
                    reason="valgrind's callgrind is the profiler")
def test_profile_manipulator(tmp_path):
    from bench import profile_kernels

    out = tmp_path / "p.md"
    assert profile_kernels.main(["--model", "manipulator", "--calls", "5", "--out", str(out)]) == 0
    rows = [ln.split("|")[1:-1] for ln in out.read_text().splitlines() if ln.startswith("| manipulator_") or ln.startswith("| all ")]
    kernels = json.loads((ROOT / "generated/manipulator/manifest.json").read_text())["kernels"]
    single = [k["name"] for k in kernels if k["kind"] not in ("jacobian", "jacobian_dot_qdot")]
    assert [r[0].strip() for r in rows[:len(single)]] == single and len(rows) == len(single) + 2
    for r in rows:
        ir, callees, code, ops = float(r[1]), float(r[2]), int(r[6]), int(r[7])
        assert 0 < callees < ir and code > 0 and ops > 0, r


def test_profile_bad_model(capsys):
    from bench import profile_kernels

    with pytest.raises(SystemExit) as exc:
        profile_kernels.main(["--model", "no_such_model"])
    assert exc.value.code == 2 and "argument --model" in capsys.readouterr().err

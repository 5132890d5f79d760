"""scripts/compare_outputs.py: two output folders agree when only wall times differ, and every
other difference (a number, a missing or extra file) is reported with exit 1."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(a, b):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "compare_outputs.py"), str(a), str(b)],
                          capture_output=True, text=True)


def _folder(path: Path, value: float, seconds: float, extra: bool = False) -> Path:
    (path / "study").mkdir(parents=True)
    (path / "study" / "summary.json").write_text(json.dumps({"peak": value, "timing": {"seconds": seconds}}))
    (path / "study" / "grid.csv").write_text("q,v\n0,1\n")
    if extra:
        (path / "study" / "more.png").write_bytes(b"x")
    return path


def test_only_wall_times_differ(tmp_path):
    p = _run(_folder(tmp_path / "a", 1.5, 3.0), _folder(tmp_path / "b", 1.5, 9.0))
    assert p.returncode == 0, p.stdout
    assert "0 differences" in p.stdout


def test_a_result_or_a_file_differs(tmp_path):
    p = _run(_folder(tmp_path / "a", 1.5, 3.0), _folder(tmp_path / "b", 1.5000001, 3.0, extra=True))
    assert p.returncode == 1
    assert "differs: study/summary.json" in p.stdout and "only in" in p.stdout and "more.png" in p.stdout


def test_a_missing_folder_is_named(tmp_path):
    p = _run(tmp_path / "nope", tmp_path)
    assert p.returncode == 2 and "old: " in p.stderr and "Traceback" not in p.stderr

"""bindings/sweep/chunked.py, in this process (--workers 0): a chunked run of other inputs leaves
the previous complete output as it was until its own is complete (Ctrl-C included), a second run
into a folder being written is refused naming the first one's pid, and --resume computes again
every kept chunk whose bytes do not match the hash in its name, ending with the clean run's grid."""
from __future__ import annotations

import json
import os

import pytest

pa = pytest.importorskip("pyarrow")
pytest.importorskip("distributed")

from bindings.cli import output  # noqa: E402
from bindings.runner import cluster, store  # noqa: E402
from support.cli import call, leftovers, one_line, snapshot  # noqa: E402

A = ["manipulator", "--step", "10", "--chunk", "50", "--workers", "0", "--quiet"]  # 17 x 17, 6 chunks
B = ["manipulator", "--step", "9", "--chunk", "40", "--workers", "0", "--quiet"]   # 19 x 19, 10 chunks


def _interrupt_after(monkeypatch, n: int) -> None:
    """Ctrl-C while the chunk n + 1 is computed (the serial runner's call of it)."""
    real, count = cluster.call, [0]

    def call_(*a):
        count[0] += 1
        if count[0] > n:
            raise KeyboardInterrupt
        return real(*a)
    monkeypatch.setattr(cluster, "call", call_)


def test_an_interrupted_run_of_other_inputs_leaves_the_previous_output(tmp_path, capsys, monkeypatch):
    assert call("sweep", A + ["--out", str(tmp_path)], capsys)[0] == 0
    before = snapshot(tmp_path / "manipulator")
    assert "grid.csv" in before and "maps.png" in before
    _interrupt_after(monkeypatch, 3)
    rc, _, err = call("sweep", B + ["--out", str(tmp_path)], capsys)
    line = one_line(err)
    assert rc == 130 and f"{tmp_path / 'manipulator'} is as it was" in line and "--resume" in line, err
    assert snapshot(tmp_path / "manipulator") == before  # nothing of the old output removed or changed
    partial = store.partial_of(tmp_path / "manipulator")
    assert len(list((partial / "chunks").glob("*.parquet"))) == 3
    monkeypatch.undo()
    rc, _, err = call("sweep", B + ["--resume", "--out", str(tmp_path)], capsys)
    assert rc == 0, err
    assert not partial.exists() and not leftovers(tmp_path)
    assert json.loads((tmp_path / "manipulator" / "manifest.json").read_text())["resumed_chunks"] == 3
    clean = tmp_path / "clean"
    assert call("sweep", B + ["--out", str(clean)], capsys)[0] == 0
    assert (tmp_path / "manipulator" / "grid.csv").read_bytes() == (clean / "manipulator" / "grid.csv").read_bytes()


def test_a_second_run_into_a_folder_being_written_is_refused_naming_the_first(tmp_path, capsys):
    assert call("sweep", A + ["--out", str(tmp_path)], capsys)[0] == 0
    before = snapshot(tmp_path)
    with output.locked(tmp_path / "manipulator"):  # this process stands for the first run
        rc, _, err = call("sweep", B + ["--out", str(tmp_path)], capsys)
        line = one_line(err)
        assert rc == 2 and line.startswith("python -m bindings.sweep: error: argument --out: "), err
        assert f"(pid {os.getpid()}," in line and "being written by another run" in line
    assert snapshot(tmp_path) == before  # the lock file goes with its holder


def test_resume_computes_again_the_chunks_that_do_not_match_their_hash(tmp_path, capsys, monkeypatch):
    _interrupt_after(monkeypatch, 8)
    assert call("sweep", B + ["--out", str(tmp_path)], capsys)[0] == 130
    monkeypatch.undo()
    partial = store.partial_of(tmp_path / "manipulator")
    man = json.loads((partial / store.MANIFEST).read_text())
    man["chunks"] = {}  # as after a SIGKILL between two manifest writes: no chunk listed with its hash
    (partial / store.MANIFEST).write_text(json.dumps(man))
    files = sorted((partial / "chunks").glob("*.parquet"))
    assert len(files) == 8
    t = store.read_table(files[0])  # a byte flip that still parses: one number changed, a valid file
    x = t.column("drmm").to_pylist()
    x[0] += 1.0
    files[0].write_bytes(store.table_bytes(t.set_column(t.column_names.index("drmm"), "drmm", pa.array(x))))
    a, b = files[1].read_bytes(), files[2].read_bytes()  # two files swapped
    files[1].write_bytes(b)
    files[2].write_bytes(a)
    capsys.readouterr()
    rc, _, err = call("sweep", B + ["--resume", "--out", str(tmp_path)], capsys)
    line = one_line(err)
    assert rc == 0 and "3 chunk file(s) whose bytes do not match the hash in their name" in line, err
    clean = tmp_path / "clean"
    assert call("sweep", B + ["--out", str(clean)], capsys)[0] == 0
    assert (tmp_path / "manipulator" / "grid.csv").read_bytes() == (clean / "manipulator" / "grid.csv").read_bytes()

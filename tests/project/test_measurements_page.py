"""bench/measurements.py, the builder of docs/measurements.md, on a fake result folder: two
benchmarks recorded by its own ``record`` (trivial shell commands, no timing), the page built from
them with the header and one section each, and refused, the existing page left as it was, when a
result is missing, failed or from another run."""
from __future__ import annotations

import json

import pytest

from bench import measurements as ms

TARGETS = ["bench-load", "bench-sweep"]
TABLE = "echo '| robot | ours [ms] |'; echo '|---|---|'; echo '| ur5 | 1.0 |'"


def _record(results, target, *commands, knobs=()):
    argv = ["record", target, "--results", str(results)]
    for k in knobs:
        argv += ["--knob", k]
    return ms.main([*argv, "--", *commands])


@pytest.fixture
def results(tmp_path, monkeypatch):
    monkeypatch.setenv("BENCH_RUN_ID", "run-1")
    d = tmp_path / "build" / "bench"
    assert _record(d, "bench-load", TABLE) == 0
    assert _record(d, "bench-sweep", "echo 'C sweep 1.0 ms'", "echo bench_manipulator: done") == 0
    return d


def test_record_keeps_the_output_and_its_tables(results):
    res = json.loads((results / "bench-load.json").read_text())
    assert res["target"] == "bench-load" and res["status"] == "ok" and res["run_id"] == "run-1"
    assert res["commands"][0]["tables"] == [{"header": ["robot", "ours [ms]"], "rows": [["ur5", "1.0"]]}]
    assert res["commit"] and isinstance(res["dirty"], bool)
    assert {"cpu", "cores", "memory", "os"} <= set(res["machine"])
    assert {"C compiler", "numpy", "cffi"} <= set(res["versions"])


def test_page_has_the_header_and_a_section_per_benchmark(results, tmp_path):
    out = tmp_path / "docs" / "measurements.md"
    assert ms.main(["page", "--results", str(results), "--out", str(out), "--targets", *TARGETS,
                    "--run-id", "run-1"]) == 0
    text = out.read_text()
    assert text.startswith("# Measurements\n")
    for field in ("| page written |", "| benchmarks ran |", "| machine |", "cores", "| OS |", "| commit |",
                  "| C compiler |", "| numpy |", "| cffi |", "| Pinocchio (pin) |", "| MuJoCo |", "| CasADi |"):
        assert field in text, field
    assert "UTC" in text
    load, sweep = text.index("## `make bench-load`"), text.index("## `make bench-sweep`")
    assert load < sweep  # the order asked for
    assert ms.BENCHES["bench-load"] in text and ms.BENCHES["bench-sweep"] in text
    assert "| ur5 | 1.0 |" in text[load:sweep]  # a table as a table
    assert "$ echo 'C sweep 1.0 ms'" in text[sweep:] and "C sweep 1.0 ms" in text[sweep:]
    assert "Quick run" not in text and "separate runs" not in text
    assert [p.name for p in out.parent.iterdir()] == ["measurements.md"]  # no temporary file left


def test_a_quick_run_says_so(results, tmp_path):
    assert _record(results, "bench-load", TABLE, knobs=["BENCH_QUICK=1"]) == 0
    text = ms.page(results, TARGETS)
    assert "Quick run" in text and "`make bench-load BENCH_QUICK=1`" in text


def _refused(results, tmp_path, capsys, **kw):
    out = tmp_path / "measurements.md"
    out.write_text("the old page\n")
    argv = ["page", "--results", str(results), "--out", str(out), "--targets", *TARGETS]
    if kw.get("run_id"):
        argv += ["--run-id", kw["run_id"]]
    assert ms.main(argv) == 1
    assert out.read_text() == "the old page\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    return capsys.readouterr().err


def test_a_failed_benchmark_leaves_the_page_as_it_was(results, tmp_path, capsys):
    assert _record(results, "bench-sweep", "echo started", "exit 3", "echo never") == 3
    res = json.loads((results / "bench-sweep.json").read_text())
    assert res["status"] == "failed" and len(res["commands"]) == 2
    assert "bench-sweep: failed" in _refused(results, tmp_path, capsys)
    with pytest.raises(ms.PageError):
        ms.page(results, TARGETS)


def test_a_missing_benchmark_leaves_the_page_as_it_was(results, tmp_path, capsys):
    (results / "bench-load.json").unlink()
    assert "bench-load: no result file" in _refused(results, tmp_path, capsys)


def test_another_runs_result_is_refused_when_the_run_is_named(results, tmp_path, capsys):
    assert "recorded by another run" in _refused(results, tmp_path, capsys, run_id="run-2")


def test_a_skipped_benchmark_is_a_section_that_says_why(results):
    assert ms.main(["record", "bench-sweep", "--results", str(results), "--skip", "numpy is not installed"]) == 0
    text = ms.page(results, TARGETS)
    assert "**Skipped**: numpy is not installed." in text and "Skipped here" in text


def test_the_benchmarks_are_make_benchs(capsys):
    assert ms.main(["targets"]) == 0
    assert capsys.readouterr().out.split() == list(ms.BENCHES)
    assert "bench-load" in ms.BENCHES and "bench-cluster" in ms.BENCHES

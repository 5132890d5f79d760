"""bench/count_kernels.py (make bench-counts): on the double pendulum, one row per quantity with
both sides' counts positive and the ratio theirs; its reachable-code sum and its per-call
arithmetic on made-up counts. The run needs valgrind and Pinocchio's C++ side (the pin wheel's
cmeel prefix with Eigen's and urdfdom's headers) and is skipped without them."""
from __future__ import annotations

import json
import shutil
import subprocess
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PREFIX = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
PIN_NEEDS = ("include/pinocchio/algorithm/crba.hpp", "include/eigen3/Eigen/Core",
             "include/urdfdom_headers/urdf_model/model.h", "lib/libpinocchio_parsers.so",
             "share/example-robot-data/robots/double_pendulum_description/urdf/double_pendulum.urdf")


def _make_vars(*names: str) -> dict[str, str]:
    """bench.mk's values of the variables, as a make run from the root sees them"""
    p = subprocess.run(["make", "-s", "--no-print-directory", "-f", "bench/bench.mk", "-f", "-", "show"],
                       input="show:\n" + "".join(f"\t@echo '{n}=$({n})'\n" for n in names),
                       cwd=ROOT, capture_output=True, text=True, check=True)
    return dict(ln.split("=", 1) for ln in p.stdout.splitlines() if "=" in ln)


@pytest.mark.slow
@pytest.mark.skipif(any(shutil.which(t) is None for t in ("valgrind", "callgrind_annotate", "objdump", "nm")),
                    reason="valgrind's callgrind and binutils count")
@pytest.mark.skipif(not all((PREFIX / f).exists() for f in PIN_NEEDS),
                    reason="Pinocchio's C++ side (pin, cmeel-eigen, cmeel-urdfdom-headers) and example-robot-data")
def test_counts_double_pendulum(tmp_path, capsys):
    from bench import count_kernels

    v = _make_vars("BENCH_COUNTS_OBJ", "BENCH_RT_OBJS", "BENCH_PIN_LIBS", "CXX", "CC")
    subprocess.run(["make", "-s", "-f", "bench/bench.mk", v["BENCH_COUNTS_OBJ"], *v["BENCH_RT_OBJS"].split()],
                   cwd=ROOT, check=True, capture_output=True)
    out = tmp_path / "counts.json"
    rc = count_kernels.main(["--count-obj", str(ROOT / v["BENCH_COUNTS_OBJ"]),
                             "--rt-objs", " ".join(str(ROOT / o) for o in v["BENCH_RT_OBJS"].split()),
                             "--pin-libs", v["BENCH_PIN_LIBS"], "--cxx", v["CXX"], "--cc", v["CC"],
                             "--robots", "double_pendulum", "--modes", "auto", "--calls", "16", "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    rows = [ln.split("|")[1:-1] for ln in text.splitlines() if ln.startswith("| double_pendulum |")]
    assert [r[3].strip() for r in rows] == count_kernels.QUANTITIES
    header = next(ln for ln in text.splitlines() if ln.startswith("| model |")).split("|")[1:-1]
    for r in rows:
        assert len(r) == len(header) == 13, r
        ir_ours, ir_pin, ratio = float(r[4]), float(r[5]), float(r[6])
        assert ir_ours > 0 and ir_pin > 0 and abs(ratio - ir_ours / ir_pin) <= 0.006, r
        assert float(r[11]) > 0, r  # ours' machine code is found
        assert r[12].strip(), r  # Pinocchio's way is named
    data = json.loads(out.read_text())["models"]["double_pendulum"]
    assert data["nv"] == 2 and set(data["quantities"]) == set(count_kernels.QUANTITIES)
    # the peer is the way with the fewest instructions
    for q in data["quantities"].values():
        assert q["pin"]["Ir"] == min(w["Ir"] for w in q["pin_ways"])


def test_code_bytes_follows_calls():
    from bench.count_kernels import code_bytes

    graph = {"k": {"a", "b"}, "a": {"c"}, "b": {"c", "k"}, "c": set(), "other": {"k"}}
    sizes = {"k": 100, "a": 10, "b": 20, "c": 1, "other": 1000}
    assert code_bytes("k", graph, sizes) == 131
    assert code_bytes("a", graph, sizes) == 11


def test_per_call_is_the_difference():
    from bench.count_kernels import per_call

    a = {"f": {"Ir": 1600 + 50, "I1mr": 40, "D1mr": 30, "D1mw": 20}}
    b = {"f": {"Ir": 3200 + 50, "I1mr": 40 + 16, "D1mr": 30 + 32, "D1mw": 20}}
    d = per_call(a, b, "f", 16)
    assert d["Ir"] == 100 and d["I1mr"] == 1 and d["D1mr"] == 2 and d["D1mw"] == 0
    assert d["Ir_first"] == pytest.approx(1650 / 16)
    with pytest.raises(SystemExit):
        per_call(a, {}, "f", 16)


def test_calls_must_be_a_multiple_of_16(capsys):
    from bench import count_kernels

    with pytest.raises(SystemExit) as exc:
        count_kernels.main(["--count-obj", "x", "--rt-objs", "x", "--pin-libs", "x", "--calls", "10"])
    assert exc.value.code == 2 and "multiple of 16" in capsys.readouterr().err

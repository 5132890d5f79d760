"""The README's promises that a test can hold it to: its Python example runs as a user would run
it and prints what the README says, numbers that this test computes on its own; its C example
compiles warning-free against the runtime and the generated model and prints what the README says;
its commands exist."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import numpy as np
import pytest

from bindings import Model

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def _example(marker: str, lang: str) -> str:
    m = re.search(rf"<!-- {marker} -->\s*```{lang}\n(.*?)```", README, re.S)
    assert m, f"README.md has no {lang} example after <!-- {marker} -->"
    return m.group(1)


def _drmm(M, Jj, Jn, rtol=1e-9) -> tuple[float, int]:
    """Link j's DRMM and rank from eqs. (15), (21)-(23), in numpy: A_j = Jj M^-1 (I - B+ B),
    B = Jn M^-1, the product of A_j's singular values above rtol times the largest."""
    Minv = np.linalg.inv(M)
    B = Jn @ Minv
    A = Jj @ Minv @ (np.eye(M.shape[0]) - np.linalg.pinv(B, rcond=1e-12) @ B)
    s = np.linalg.svd(A, compute_uv=False)
    s = s[s > rtol * s[0]] if s[0] > 0 else s[:0]
    return float(np.prod(s)), len(s)


def _robots() -> Path:
    try:
        d = Path(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots"))
    except PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    if not d.is_dir():
        pytest.skip(f"example-robot-data's robots/ is not at {d}")
    return d


def test_readme_python_example_runs_and_prints_its_numbers(tmp_path):
    src = _example("python-example", "python")
    assert len([line for line in src.splitlines() if line.strip()]) <= 16, "the example is meant to be short"
    robots = _robots()
    script = tmp_path / "example.py"
    script.write_text(src)
    # as a user runs it: this interpreter, a folder outside the checkout
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    out = res.stdout

    # what the README says it prints is what it prints
    shown = re.search(r"```\n\nprints\n\n((?:    .*\n)+)", README)
    assert shown, "README.md's Python example is not followed by a 'prints' block"
    assert out.splitlines() == [line[4:] for line in shown.group(1).splitlines()]

    # and those numbers are the DRMM, computed here from M and J in numpy
    arm = Model("manipulator_paper")
    q = np.radians([-59.0, 118.0, -129.5, 141.0])
    w, _ = _drmm(arm.mass_matrix(q), arm.jacobian(q, "tip2", "xy"), arm.jacobian(q, "tip4", "xy"))
    assert f"arm: link 2's DRMM {w:.4f}\n" in out

    talos = Model.from_urdf(robots / "talos_data" / "robots" / "talos_reduced.urdf", root="left_sole_link")
    q = np.zeros(talos.nv)
    w, r = _drmm(talos.mass_matrix(q), talos.jacobian(q, "base_link", "xyz"),
                 talos.jacobian(q, "gripper_right_base_link", "xyz"))
    assert f"talos: nv {talos.nv}, the pelvis' DRMM {w:.4g}, rank {r}\n" in out


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_readme_c_example_compiles_and_runs(tmp_path):
    src = tmp_path / "example.c"
    src.write_text(_example("c-example", "c"))
    assert len([line for line in _example("c-example", "c").splitlines() if line.strip()]) <= 25
    gen = ROOT / "generated" / "manipulator"
    objs = []
    for i, c in enumerate(sorted((ROOT / "runtime").glob("*.c")) + sorted(gen.glob("*.c"))):
        o = tmp_path / f"{i}.o"
        flags = ["-Wno-unused-parameter"] if c.parent == gen else []
        subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", *flags, "-I", str(ROOT / "runtime"),
                        "-I", str(gen), "-c", str(c), "-o", str(o)], check=True)
        objs.append(str(o))
    exe = tmp_path / "example"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I", str(ROOT / "runtime"),
                    "-I", str(gen), str(src), *objs, "-lm", "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    # the same number through the Python binding of the same kernel
    M = Model("manipulator").mass_matrix(np.array([0.3, -0.7, 1.1, 0.4]))
    assert f"ok: M[0][0] = {M[0, 0]:.6f}" in out
    assert f"ok: M[0][0] = {M[0, 0]:.6f}" in README


def test_readme_names_the_two_commands():
    assert "make sweep" in README and "make test" in README
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci

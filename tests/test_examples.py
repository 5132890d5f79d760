"""The C library as a product: ``make lib`` and ``make install PREFIX=...`` give an installed tree
from which the examples in examples/ build with plain ``cc`` and run with no Python and no
LD_LIBRARY_PATH; their printed numbers agree with the bindings."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bindings import Model

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
WARN = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"]

pytestmark = pytest.mark.skipif(
    shutil.which("cc") is None or shutil.which("make") is None, reason="needs cc and make"
)


def _humanoid() -> str | None:
    """The generated model with a point named head, preferring the paper's 18 coordinates."""
    found = []
    for man in sorted((ROOT / "generated").glob("*/manifest.json")):
        d = json.loads(man.read_text())
        if any(p["name"] == "head" for p in d.get("points", [])):
            found.append((d["nv"] != 18, d["model"]))
    return min(found)[1] if found else None


@pytest.fixture(scope="module")
def prefix(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("prefix")
    jobs = f"-j{os.cpu_count() or 1}"
    subprocess.run(["make", "-s", jobs, "lib"], cwd=ROOT, check=True, capture_output=True)
    subprocess.run(["make", "-s", "install", f"PREFIX={p}"], cwd=ROOT, check=True, capture_output=True)
    return p


def _cc_static(prefix: Path, src: Path, exe: Path, *flags: str) -> None:
    subprocess.run(["cc", *WARN, *flags, f"-I{prefix}/include/drm", str(src), str(prefix / "lib" / "libdrm.a"),
                    "-lm", "-o", str(exe)], check=True)


def _run(exe: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("LD_LIBRARY_PATH", "PYTHONPATH")}
    return subprocess.run([str(exe)], capture_output=True, text=True, env=env, timeout=60)


def test_installed_tree(prefix):
    inc = prefix / "include" / "drm"
    for h in (ROOT / "runtime").glob("*.h"):
        assert (inc / h.name).is_file() == (h.name not in ("internal.h", "walker_internal.h")), h.name
    for man in (ROOT / "generated").glob("*/manifest.json"):
        m = man.parent.name
        assert (inc / f"{m}.h").is_file() and (inc / f"{m}_model.h").is_file()
        assert (inc / f"{m}_walker.h").is_file() == (man.parent / f"{m}_walker.h").is_file()
        assert (prefix / "share" / "drm" / m / "manifest.json").read_text() == man.read_text()
    assert (prefix / "lib" / "libdrm.a").is_file()
    assert (prefix / "lib" / "libdrm.so").resolve().is_file()
    pc = (prefix / "lib" / "pkgconfig" / "drm.pc").read_text()
    assert f"prefix={prefix}" in pc and "Cflags: -I${includedir}/drm" in pc and "-ldrm -lm" in pc


def _rows(out: str) -> list[tuple[int, float, float]]:
    return [(int(a), float(b), float(c)) for a, b, c in re.findall(r"^\s*(\d+)\s+([\d.]+)\s+([\d.e+-]+)\s", out, re.M)]


def test_nullspace_drmm_climbs_with_the_hand_still(prefix, tmp_path):
    exe = tmp_path / "nullspace_drmm"
    _cc_static(prefix, EXAMPLES / "nullspace_drmm.c", exe)
    r = _run(exe)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = _rows(r.stdout)
    assert len(rows) >= 5 and rows[0][0] == 0
    drmm = [d for _, d, _ in rows]
    assert all(b >= a for a, b in zip(drmm, drmm[1:])), drmm  # rising at every report
    assert drmm[-1] > 1.5 * drmm[0]
    assert max(drift for _, _, drift in rows) < 1e-6
    assert "ok: DRMM rose" in r.stdout
    # the starting DRMM is the one the bindings compute
    from bindings import drm

    arm = Model("manipulator")
    q = np.radians([-30.0, 60.0, -60.0, 60.0])
    e = drm(arm.mass_matrix(q), arm.jacobian(q, "tip2", "xy"), arm.jacobian(q, "tip4", "xy"))
    assert f"{e.measure:12.6f}".strip() == f"{drmm[0]:.6f}"


def test_nullspace_drmm_through_pkg_config(prefix, tmp_path):
    if shutil.which("pkg-config") is None:
        pytest.skip("no pkg-config")
    env = dict(os.environ, PKG_CONFIG_PATH=str(prefix / "lib" / "pkgconfig"))
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "drm"], env=env, check=True, capture_output=True,
                           text=True).stdout.split()
    exe = tmp_path / "nullspace_drmm_shared"
    subprocess.run(["cc", *WARN, str(EXAMPLES / "nullspace_drmm.c"), *flags, "-o", str(exe)], check=True)
    r = _run(exe)  # the shared library, found through the rpath pkg-config gives
    assert r.returncode == 0, r.stdout + r.stderr


def test_visual_lifting_on_the_humanoid(prefix, tmp_path):
    name = _humanoid()
    if name is None:
        pytest.skip("no generated model has a point named head")
    exe = tmp_path / "visual_lifting"
    _cc_static(prefix, EXAMPLES / "visual_lifting.c", exe, f"-DDRM_EXAMPLE_MODEL={name}")
    r = _run(exe)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"model {name}" in r.stdout
    cost = re.search(r"cost per cycle: median (\d+) ns, p99 (\d+) ns", r.stdout)
    assert cost, r.stdout
    assert 0 < int(cost.group(1)) < 1_000_000  # well inside the 1 ms of a 1 kHz cycle
    assert "cycles: 10000 at 1000 Hz" in r.stdout
    # tau_h at t = 0 (q = 0) against the bindings: J_h[:3]^T K_p (p_d - p_h), p_d 5 cm above the head
    h = Model(name)
    q = np.zeros(h.nv)
    up = -h.gravity_vector / np.linalg.norm(h.gravity_vector)
    dp = np.diag([20.0, 290.0, 1100.0]) @ (0.05 * up)
    want = h.jacobian(q, "head")[:3].T @ dp
    line = re.search(r"^t =\s+0\.000 s .* tau_h = (.*) N m$", r.stdout, re.M)
    got = np.array([float(v) for v in line.group(1).split()])
    assert got.shape == (h.nv,)
    np.testing.assert_allclose(got, want, atol=1.5e-3)

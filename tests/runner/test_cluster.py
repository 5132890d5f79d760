"""bindings/runner/cluster.py and store.py: the chunked studies on real Dask processes over loopback (issue 16): a `dask scheduler` and two
`dask worker` processes on 127.0.0.1 (free ports), the study client as a subprocess; a worker
SIGKILLed mid-run, a client SIGKILLed and resumed, a chunk that raises. Every result is compared
with the serial run (--workers 0) of the same inputs, byte for byte. Every process is stopped by
the fixture, every wait is bounded; nothing is timed."""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pq = pytest.importorskip("pyarrow.parquet")
pytest.importorskip("distributed")

from bindings.sweep.__main__ import main as sweep  # noqa: E402

pytestmark = pytest.mark.slow  # a real Dask scheduler and workers on loopback

# `python -m dask` on this interpreter, not the `dask` console script: a copied venv's scripts can
# name another interpreter, whose workers would run other code (and fail the version check)
DASK = [sys.executable, "-m", "dask"]
WAIT_S = 180  # the longest any one step may take before the test fails (a loaded 2-core machine)
# 10 short walks (4 steps each, ~0.3 s) and a 17 x 17 manipulator grid in 6 chunks
GRID = "gain=900:1100:100,swap_rule=flat|strike,k_ankle=0|10"
WALK = ["walking", "--grid", GRID, "--walking-steps", "4", "--quiet"]
MANIP = ["manipulator", "--step", "10", "--chunk", "50", "--quiet"]
# 4 postures (7 measures) and a crouch series of 2 x 5 depths, 4 measures a chunk: 5 chunks
HUMAN = ["humanoid", "--humanoid-crouch-steps", "5", "--chunk", "4", "--quiet"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _until(cond, what: str, timeout: float = WAIT_S, every: float = 0.05):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = cond()
        if v:
            return v
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def _stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(10)


class Cluster:
    def __init__(self, tmp: Path, worker_env: dict | None = None):
        self.tmp = tmp
        self.worker_env = worker_env or {}
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.procs: list = []
        self.workers: list = []

    def _spawn(self, args, log: str, env=None) -> subprocess.Popen:
        fh = open(self.tmp / log, "ab")
        p = subprocess.Popen(args, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             start_new_session=True, cwd=self.tmp, env=env)
        fh.close()
        self.procs.append(p)
        return p

    def start(self) -> "Cluster":
        self._spawn([*DASK, "scheduler", "--host", "127.0.0.1", "--port", str(self.port), "--no-dashboard"],
                    "scheduler.log")
        self.add_workers(2)
        return self

    def add_workers(self, n: int) -> None:
        for _ in range(n):
            i = len(self.workers)
            d = self.tmp / f"worker{i}"
            d.mkdir()
            self.workers.append(self._spawn([*DASK, "worker", self.address, "--nthreads", "1", "--no-nanny",
                                             "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{i}",
                                             "--local-directory", str(d), "--death-timeout", "60"],
                                            f"worker{i}.log",
                                            # each worker its own library cache: what it compiles is its own
                                            env=dict(os.environ, DRM_KERNELS_CACHE=str(d / "cache"),
                                                     **self.worker_env)))
        self.wait_workers(sum(1 for w in self.workers if w.poll() is None))

    def client(self):
        from distributed import Client
        return Client(self.address, timeout=60)

    def wait_workers(self, n: int) -> None:
        def up():
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=1):
                    return True
            except OSError:
                return False
        _until(up, "the scheduler's port")
        with self.client() as c:
            c.wait_for_workers(n, timeout=WAIT_S)
            _until(lambda: len(c.scheduler_info()["workers"]) == n, f"{n} workers exactly")

    def stop(self) -> None:
        for p in reversed(self.procs):
            _stop(p)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        yield c.start()
    finally:
        c.stop()


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The serial runs (--workers 0, in this process) every cluster run is compared with."""
    d = tmp_path_factory.mktemp("serial")
    assert sweep(WALK + ["--workers", "0", "--out", str(d)]) == 0
    assert sweep(MANIP + ["--workers", "0", "--out", str(d)]) == 0
    assert sweep(MANIP[:-3] + ["--quiet", "--out", str(d / "legacy")]) == 0  # the in-process study, unchunked
    assert sweep(HUMAN + ["--workers", "0", "--out", str(d)]) == 0
    assert sweep(HUMAN[:-3] + ["--quiet", "--out", str(d / "legacy")]) == 0
    return d


REFUSED = [
    (["humanoid", "--resume", "--workers", "0"], ["argument --resume:", "nothing to resume"]),
    (["walking", "--workers", "2"], ["argument --workers:", "only as a grid", "--grid"]),
    (["manipulator", "--grid", "gain=1:2:1"], ["argument --grid:", "walking study, which is not named"]),
    (["manipulator", "--workers", "1", "--scheduler", "tcp://127.0.0.1:1"], ["argument --scheduler:", "not both"]),
    (["manipulator", "--scheduler", "http://x"], ["argument --scheduler:", "tcp://HOST:PORT"]),
    (["manipulator", "--workers", "-1"], ["argument --workers:", "[0, 1024]"]),
    (["walking", "--grid", "gain=1:2"], ["argument --grid:", "LO:HI:STEP"]),
    (["walking", "--grid", "foo=1|2"], ["argument --grid:", "unknown walker parameter 'foo'"]),
    (["walking", "--grid", "gain=-5|3"], ["argument --grid:", "gain: must be finite"]),
    (["walking", "--grid", "gain=900|900"], ["argument --grid:", "each value once"]),
    (["walking", "--grid", "swap_rule=flat|nope"], ["argument --grid:", "swap_rule: expected one of"]),
    (["walking", "--grid", "gain=900", "--walking-gains", "900"], ["argument --walking-gains:", "not with --grid"]),
    (["manipulator", "--resume", "--workers", "0"], ["argument --resume:", "nothing to resume"]),
]


@pytest.mark.parametrize("argv,words", REFUSED)
def test_a_chunking_option_that_does_not_apply_is_one_line(argv, words, tmp_path, capsys):
    try:
        rc = sweep(argv + ["--out", str(tmp_path)])
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("python -m bindings.sweep: error: "), err
    assert all(w in lines[0] for w in words), lines[0]


def _client(args, out: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bindings.sweep", *args, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)


def _finish(p: subprocess.Popen) -> tuple[int, str, str]:
    try:
        out, err = p.communicate(timeout=WAIT_S)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        raise AssertionError(f"the study client did not finish in {WAIT_S} s: {err[-2000:]}")
    return p.returncode, out, err


def _same_as_serial(out: Path, serial: Path, study: str, files=("grid.csv",)) -> None:
    for f in files:
        assert (out / study / f).read_bytes() == (serial / study / f).read_bytes(), f"{study}/{f} differs"
    man = json.loads((out / study / "manifest.json").read_text())
    ref = json.loads((serial / study / "manifest.json").read_text())
    assert man["complete"] and man["study_key"] == ref["study_key"]
    assert sorted(man["chunks"]) == sorted(ref["chunks"]) and man["chunks_done"] == man["chunk_count"]
    for k, c in man["chunks"].items():  # every chunk once, the same bytes as the serial run's
        assert c["sha256"] == ref["chunks"][k]["sha256"], k
    files_on_disk = sorted(p.name for p in (out / study / "chunks").iterdir() if not p.name.startswith("."))
    assert files_on_disk == sorted(c["file"].split("/")[-1] for c in man["chunks"].values())


def _walk_cells(folder: Path) -> list:
    t = pq.read_table(folder / "walking" / "grid.parquet")
    return [(r["gain"], r["swap_rule"], r["k_ankle"]) for r in t.to_pylist()]


def test_manipulator_grid_on_the_cluster_is_the_serial_run(cluster, serial, tmp_path):
    p = _client(MANIP + ["--scheduler", cluster.address], tmp_path)
    rc, _, err = _finish(p)
    assert rc == 0, err
    _same_as_serial(tmp_path, serial, "manipulator")
    # the unchunked in-process study wrote the same grid
    assert (tmp_path / "manipulator" / "grid.csv").read_bytes() == \
        (serial / "legacy" / "manipulator" / "grid.csv").read_bytes()


HUMAN_FILES = ("posture_upright.png", "posture_crouched.png", "posture_midstance.png", "posture_toe_off.png",
               "drmsi_crouch.png")


def _summary(folder: Path) -> dict:
    s = json.loads((folder / "humanoid" / "summary.json").read_text())
    s.pop("seconds")  # the only number that is a time
    return s


def test_humanoid_on_the_cluster_is_the_serial_run(cluster, serial, tmp_path):
    p = _client(HUMAN + ["--scheduler", cluster.address], tmp_path)
    rc, _, err = _finish(p)
    assert rc == 0, err
    _same_as_serial(tmp_path, serial, "humanoid", HUMAN_FILES)
    assert json.loads((tmp_path / "humanoid" / "manifest.json").read_text())["chunk_count"] == 5
    # the same summary and figures as the serial run and as the in-process study, unchunked
    for ref in (serial, serial / "legacy"):
        assert _summary(tmp_path) == _summary(ref)
        for f in HUMAN_FILES:
            assert (tmp_path / "humanoid" / f).read_bytes() == (ref / "humanoid" / f).read_bytes(), f


def test_a_chunk_that_raises_is_reported_and_the_rest_finishes(cluster, tmp_path):
    # crouch 1.5 puts a foot below the floor: walk.run raises ValueError in that chunk only
    p = _client(["walking", "--grid", "crouch=0.21|1.5|0.25", "--walking-steps", "2", "--quiet",
                 "--scheduler", cluster.address], tmp_path)
    rc, _, err = _finish(p)
    assert rc == 4, err
    man = json.loads((tmp_path / ".walking.partial" / "manifest.json").read_text())  # kept for a re-run
    assert list(man["failed"].values())[0]["inputs"] == {"cells": [{"crouch": 1.5}]}
    key = next(iter(man["failed"]))
    line = [ln for ln in err.splitlines() if key in ln]
    assert line and '"crouch": 1.5' in line[0] and "below the floor" in line[0], err
    assert man["chunks_done"] == 2 and not man["complete"]
    assert not (tmp_path / "walking" / "grid.csv").exists()  # nothing derived from an incomplete store


def test_a_killed_client_resumes(cluster, serial, tmp_path):
    p = _client(WALK + ["--scheduler", cluster.address], tmp_path)
    chunks = tmp_path / ".walking.partial" / "chunks"  # the store being built, beside DIR/walking
    try:
        _until(lambda: p.poll() is not None or len(list(chunks.glob("*.parquet"))) >= 3, "3 chunks written")
        assert p.poll() is None, "the client finished before it could be killed"
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(30)
    finally:
        if p.poll() is None:
            p.kill()
        p.communicate()
    before = {f.name: (f.stat().st_ino, f.stat().st_mtime_ns) for f in chunks.glob("*.parquet")}
    assert 3 <= len(before) < 12
    assert not (tmp_path / "walking" / "grid.csv").exists()
    q = _client([a for a in WALK if a != "--quiet"] + ["--scheduler", cluster.address, "--resume"], tmp_path)
    rc, _, err = _finish(q)
    assert rc == 0, err
    assert f"{len(before)} already in" in err
    after = {f.name: (f.stat().st_ino, f.stat().st_mtime_ns) for f in (tmp_path / "walking" / "chunks").glob("*.parquet")}
    assert all(after[k] == v for k, v in before.items())  # the finished chunks were not computed again
    _same_as_serial(tmp_path, serial, "walking", ("grid.csv", "grid.parquet"))


def test_a_worker_killed_mid_run_loses_nothing(cluster, serial, tmp_path):
    from distributed import Client
    p = _client(WALK + ["--scheduler", cluster.address], tmp_path)
    chunks = tmp_path / ".walking.partial" / "chunks"
    try:
        _until(lambda: p.poll() is not None or len(list(chunks.glob("*.parquet"))) >= 2, "2 chunks written")
        with Client(cluster.address, timeout=60) as c:
            pids = c.run(os.getpid)

            def busy():  # a worker with a task running on it
                return next((w for w, ts in c.processing().items() if ts), None)
            victim = _until(lambda: p.poll() is not None or busy(), "a busy worker")
            assert p.poll() is None, "the client finished before a worker could be killed"
            os.kill(pids[victim], signal.SIGKILL)
        rc, _, err = _finish(p)
    finally:
        _stop(p)
    assert rc == 0, err
    _same_as_serial(tmp_path, serial, "walking", ("grid.csv", "grid.parquet"))
    cells = _walk_cells(tmp_path)
    assert len(cells) == len(set(cells)) == 12 and cells == _walk_cells(serial)
    cluster.add_workers(1)  # two workers again for whatever runs next


def test_a_local_cluster_writes_what_the_scheduler_does(cluster, serial, tmp_path):
    p = _client(WALK + ["--workers", "2"], tmp_path / "local")
    rc, _, err = _finish(p)
    assert rc == 0, err
    q = _client(WALK + ["--scheduler", cluster.address], tmp_path / "sched")
    rc, _, err = _finish(q)
    assert rc == 0, err
    for d in ("local", "sched"):
        _same_as_serial(tmp_path / d, serial, "walking", ("grid.csv", "grid.parquet", "grid.png"))


def test_an_out_of_tree_model_reaches_workers_that_lack_its_folder(cluster, tmp_path, monkeypatch):
    """robot --samples with --model ur5, a path relative to the client's folder that the workers
    (another working folder, their own library caches) cannot resolve: they get the generated
    sources by content hash, compile them once, and the samples equal the unchunked study's."""
    pytest.importorskip("casadi", reason="python -m codegen needs CasADi")
    import numpy as np
    from oracles.pinocchio import robots_dir
    d = robots_dir()
    if d is None:
        pytest.skip("example-robot-data is not installed")
    root = Path(__file__).resolve().parents[2]
    subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(d / "ur_description/urdf/ur5_robot.urdf"),
                    "--out", str(tmp_path / "ur5")], cwd=root, check=True, capture_output=True, timeout=WAIT_S)
    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "client-cache"))
    monkeypatch.chdir(tmp_path)
    R = ["robot", "--model", "ur5", "--hand", "tool0", "--link", "wrist_2_link", "--samples", "3000",
         "--robot-opt", "O1", "--quiet"]
    assert sweep(R + ["--out", "serial"]) == 0
    p = _client(R + ["--chunk", "700", "--scheduler", cluster.address], Path("chunked"), cwd=tmp_path)
    rc, _, err = _finish(p)
    assert rc == 0, err
    with np.load("serial/robot/samples.npz") as a, np.load("chunked/robot/samples.npz") as b:
        assert a.files == b.files and all(np.array_equal(a[k], b[k]) for k in a.files)
    man = json.loads(Path("chunked/robot/manifest.json").read_text())
    sha = man["inputs"]["model_sources_sha256"]
    shipped = [w for w in cluster.tmp.glob("worker*/cache/shipped/*") if sha.startswith(w.name)]
    assert shipped and all((w / "manifest.json").is_file() for w in shipped)
    assert all(list(w.parent.parent.glob("ur5-*.so")) for w in shipped)  # compiled there, once


def test_a_worker_killed_mid_chunk_of_the_manipulator_grid_loses_nothing(serial, tmp_path):
    """A cluster of its own whose workers hold every computed chunk until the test releases them
    (bindings.runner.cluster.FAULT_HOLD): the worker holding the first chunk is SIGKILLed with its
    result computed and not delivered; the scheduler runs that chunk again on the other worker.
    Every (q2, q4) must then be in the store exactly once and every file equal the serial run's."""
    hold = tmp_path / "hold"
    hold.mkdir()
    c = Cluster(tmp_path / "dask", worker_env={"DRM_SWEEP_FAULT_HOLD": str(hold)})
    c.tmp.mkdir()
    out = tmp_path / "out"
    p = None
    try:
        c.start()
        p = _client(MANIP + ["--scheduler", c.address], out)
        first = _until(lambda: p.poll() is not None or sorted(hold.glob("*.started")), "a chunk held by a worker")
        assert p.poll() is None, "the client finished before a worker could be killed"
        key, pid = first[0].name.rsplit(".", 2)[:2]
        os.kill(int(pid), signal.SIGKILL)
        victim = next(w for w in c.workers if w.pid == int(pid))
        victim.wait(30)
        (hold / "release").touch()
        rc, _, err = _finish(p)
    finally:
        (hold / "release").touch()
        if p is not None:
            _stop(p)
        c.stop()
    assert rc == 0, err
    # the killed worker's chunk was computed again, by the other worker
    runs = {f.name.rsplit(".", 2)[1] for f in hold.glob(f"{key}.*.started")}
    assert pid in runs and len(runs) == 2, runs
    _same_as_serial(out, serial, "manipulator", ("grid.csv", "maps.png", "peaks.png"))
    import pyarrow as pa
    t = pa.concat_tables([pq.read_table(f) for f in sorted((out / "manipulator" / "chunks").iterdir())])
    cells = list(zip(t.column("q2_deg").to_pylist(), t.column("q4_deg").to_pylist()))
    assert len(cells) == len(set(cells)) == 17 * 17  # every posture once


def test_the_humanoid_resumes_from_its_chunks(serial, tmp_path, capsys):
    """In this process (--workers 0): two chunk files and the derived files removed, --resume
    computes only those two chunks and derives the same summary and figures again."""
    assert sweep(HUMAN + ["--workers", "0", "--out", str(tmp_path)]) == 0
    d = tmp_path / "humanoid"
    chunks = sorted((d / "chunks").glob("*.parquet"))
    assert len(chunks) == 5
    kept = {f.name: f.stat().st_mtime_ns for f in chunks[::2]}
    for f in chunks[1::2] + [d / "summary.json", *[d / n for n in HUMAN_FILES]]:
        f.unlink()
    capsys.readouterr()
    assert sweep([a for a in HUMAN if a != "--quiet"] + ["--workers", "0", "--resume", "--out", str(tmp_path)]) == 0
    assert "5 chunks, 3 already in" in capsys.readouterr().err
    assert all((d / "chunks" / k).stat().st_mtime_ns == v for k, v in kept.items())  # not computed again
    _same_as_serial(tmp_path, serial, "humanoid", HUMAN_FILES)
    assert _summary(tmp_path) == _summary(serial)


def test_the_default_runs_a_one_chunk_study_in_process_and_says_so(tmp_path, capsys):
    """No chunking option: a local cluster of the cores is the default, but the default humanoid
    (39 measures, one chunk) runs unchunked in this process, and says so on stderr."""
    assert sweep(["humanoid", "--humanoid-postures", "crouched", "--humanoid-crouch-steps", "2",
                  "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "humanoid: its work is one chunk" in err and "runs in this process, unchunked" in err, err
    assert not (tmp_path / "humanoid" / "manifest.json").exists()  # the in-process study's folder
    assert json.loads((tmp_path / "humanoid" / "summary.json").read_text())["postures"]["crouched"]


def test_the_default_runner_is_a_local_cluster_of_the_cores():
    """(no cluster started) more than one chunk and no option: chunked, on default_workers()
    processes; --workers 0 is serial; a one-chunk study is not chunked and says why."""
    from bindings.cli import options as _cli
    from bindings.runner import cluster as C
    from bindings.sweep import chunked as _chunked, common as _common, humanoid, manipulator
    ap = _cli.Parser(prog="t")
    ap.add_argument("study", nargs="*")
    ap.add_argument("--quiet", action="store_true")
    _common.add_task_arguments(ap)
    studies = {"manipulator": manipulator, "humanoid": humanoid}
    for mod in studies.values():
        mod.add_arguments(ap)
    _chunked.add_arguments(ap, studies)
    big = ap.parse_args(["manipulator", "--step", "0.5"])  # 128 881 postures: 2 chunks
    assert _chunked.mode("manipulator", manipulator, big, studies) == (True, None)
    r = _chunked.make_runner(big)
    assert r.workers == C.default_workers() >= 1 and not r.serial
    assert _chunked.make_runner(ap.parse_args(["manipulator", "--workers", "0"])).serial
    small = ap.parse_args(["manipulator"])  # the paper's 32 041 postures: one chunk
    chunked, note = _chunked.mode("manipulator", manipulator, small, studies)
    assert not chunked and "one chunk" in note
    assert _chunked.mode("humanoid", humanoid, ap.parse_args(["humanoid", "--humanoid-crouch-steps", "600"]),
                         studies)[0]


# -- a scheduler that does not answer, or has no worker: one line within --connect-timeout ----------
BOUND_S = 60  # "does not hang": the command ends within this when --connect-timeout is 2 s


def _refused_within_bound(argv, tmp_path, words) -> None:
    p = _client(["manipulator", "--step", "30", "--quiet", *argv], tmp_path / "out")
    try:
        _out, err = p.communicate(timeout=BOUND_S)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise AssertionError(f"{argv}: still running after {BOUND_S} s") from None
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("python -m bindings.sweep: error: argument --scheduler: "), lines[0]
    assert all(w in lines[0] for w in words), lines[0]


def test_a_web_server_for_a_scheduler_is_one_line_within_the_timeout(tmp_path):
    import http.server
    import threading
    srv = http.server.HTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    th = threading.Thread(target=srv.serve_forever, daemon=True)
    th.start()
    try:
        addr = f"tcp://127.0.0.1:{srv.server_address[1]}"
        _refused_within_bound(["--scheduler", addr, "--connect-timeout", "2"], tmp_path,
                              [addr, "as a Dask scheduler", "--connect-timeout 2"])
    finally:
        srv.shutdown()
        srv.server_close()


def test_a_closed_port_for_a_scheduler_is_one_line_within_the_timeout(tmp_path):
    addr = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    _refused_within_bound(["--scheduler", addr, "--connect-timeout", "2"], tmp_path, [addr, "--connect-timeout"])


def test_a_scheduler_with_no_worker_is_one_line_within_the_timeout(tmp_path):
    c = Cluster(tmp_path)
    try:
        c._spawn([*DASK, "scheduler", "--host", "127.0.0.1", "--port", str(c.port), "--no-dashboard"], "scheduler.log")
        with c.client():  # up (no worker: Client() alone does not wait for one)
            pass
        _refused_within_bound(["--scheduler", c.address, "--connect-timeout", "2"], tmp_path,
                              [c.address, "has no worker after 2 s", "dask worker"])
    finally:
        c.stop()


def _children(pid: int) -> list:
    """the child processes of ``pid``, whichever of its threads started them"""
    out = []
    for t in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out += [int(c) for c in (t / "children").read_text().split()]
        except OSError:
            pass
    return out


def _workers(pid: int) -> list:
    """the worker processes among them (not multiprocessing's resource tracker)"""
    def cmd(c):
        try:
            return Path(f"/proc/{c}/cmdline").read_bytes()
        except OSError:
            return b""
    return [c for c in _children(pid) if b"resource_tracker" not in cmd(c)]


def _python_running(pid: int) -> bool:
    """the process runs Python (it has installed Python's SIGINT handler: a SIGINT would now be a
    KeyboardInterrupt in it, not a silent death)"""
    try:
        line = next(ln for ln in Path(f"/proc/{pid}/status").read_text().splitlines() if ln.startswith("SigCgt:"))
    except (OSError, StopIteration):
        return False
    return bool(int(line.split()[1], 16) & (1 << (signal.SIGINT - 1)))


def test_ctrl_c_while_the_local_cluster_starts_is_one_line(tmp_path):
    """SIGINT to the whole process group (what a terminal's Ctrl-C does) as soon as a worker process
    runs Python (it imports distributed: the client waits inside LocalCluster()): exit status 130,
    the one line, no traceback from the client or the workers, and no worker left behind."""
    p = _client(["manipulator", "--step", "0.5", "--workers", "2", "--quiet"], tmp_path / "out")
    try:
        kids = _until(lambda: p.poll() is not None or [c for c in _workers(p.pid) if _python_running(c)],
                      "a worker process running Python", every=0.01)
        assert p.poll() is None, p.communicate()
        os.killpg(p.pid, signal.SIGINT)
        rc, _out, err = _finish(p)
    finally:
        _stop(p)
    assert "Traceback" not in err, err
    assert rc == 130, err
    assert "python -m bindings.sweep: interrupted while starting a local Dask cluster" in err, err
    assert [ln for ln in err.splitlines() if ln.startswith("python -m bindings.sweep")] == \
        [ln for ln in err.splitlines() if "interrupted" in ln], err
    _until(lambda: not any(Path(f"/proc/{k}").exists() for k in kids), "the workers to end", timeout=60)
    assert not (tmp_path / "out" / "manipulator").exists()


def test_ctrl_c_mid_run_on_a_local_cluster_is_one_line(tmp_path):
    """SIGINT to the process group once a chunk is in the store: the workers (which ignore it) print
    nothing, the client says where the chunks are kept, exit status 130."""
    p = _client(["manipulator", "--step", "0.5", "--chunk", "4000", "--workers", "2", "--quiet"], tmp_path / "out")
    chunks = tmp_path / "out" / ".manipulator.partial" / "chunks"
    try:
        _until(lambda: p.poll() is not None or list(chunks.glob("*.parquet")), "a chunk written", every=0.01)
        assert p.poll() is None, p.communicate()
        os.killpg(p.pid, signal.SIGINT)
        rc, _out, err = _finish(p)
    finally:
        _stop(p)
    assert "Traceback" not in err and rc == 130, err
    assert "is as it was; the finished chunks are kept in" in err, err

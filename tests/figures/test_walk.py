"""bindings/figures/walk.py: the walking figures and animation are written from a short real run
(bindings.gait.run, gain 950, a few steps), from runs that fall before their first step, with no
DRMSI samples and with an empty trajectory; the DRMEs are placed in the true world correctly."""
from __future__ import annotations

import base64
import copy
import re

import numpy as np
import pytest

walk = pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait  # noqa: E402
from bindings.figures import walk as W  # noqa: E402
from bindings import DEFAULT_RTOL, Model, drm  # noqa: E402

PNGS = ["fig11_states.png", "fig12_neck_3d.png", "fig13_neck_planes.png", "fig14_filmstrip.png",
        "fig15_drmsi.png", "fig16_drmsi_step.png", "fig17_locked_moments.png"]
FILES = PNGS + ["walk.html"]
S = np.diag([1.0, -1.0, 1.0])
FAST = dict(anim_frames=6, film_frames=4, dpi=50, anim_dpi=50)  # keep the suite fast


@pytest.fixture(scope="module")
def run950():
    r = gait.run(gain=950, steps=6, max_time=6.0, progress=False)
    return r["trajectory"], r["summary"]


def check_png(path, min_px=200):
    from PIL import Image

    assert path.stat().st_size > 1000, path
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert min(im.size) >= min_px, (path, im.size)
        a = np.asarray(im.convert("L"))
    assert a.std() > 1.0, f"{path} is blank"


def html_frames(path) -> list[bytes]:
    h = path.read_text()
    return [base64.b64decode(x) for x in re.findall(r'"([A-Za-z0-9+/=]{200,})"', h)]


def check_html(path, n_frames=None):
    h = path.read_text()
    assert h.startswith("<!DOCTYPE html>") and h.rstrip().endswith("</html>")
    assert path.stat().st_size < W.HTML_LIMIT_MB * 1e6
    # self-contained: nothing fetched
    assert not re.search(r'(src|href)\s*=\s*["\']?(https?:)?//', h), "external resource"
    assert "<link" not in h and "<script src" not in h
    frames = html_frames(path)
    for f in frames:
        assert f[:8] == b"\x89PNG\r\n\x1a\n"
    if n_frames is not None:
        assert len(frames) == n_frames
        assert n_frames == 0 or f'max="{n_frames - 1}"' in h
    return h


def truncated_before_first_swap(traj, summary, margin=0.3):
    """The run cut `margin` s before its first swap, reported as a fall there (0 steps)."""
    ts = [e["t"] for e in summary["state_sequence"] if e["event"] == "swap"]
    assert ts, "the gain-950 run should make one step"
    t_fall = ts[0] - margin
    keep = traj["t"] <= t_fall
    per_sample = ("drmsi_t", "drmsi", "drmsi_hundredfold")
    n = len(traj["t"])
    tr = {k: (v[keep] if k not in per_sample and np.ndim(v) and len(v) == n else v) for k, v in traj.items()}
    for k in ("swap_t", "swap_q", "swap_qd"):
        tr[k] = traj[k][:0]
    kd = traj["drmsi_t"] <= t_fall
    for k in per_sample:
        tr[k] = traj[k][kd]
    su = copy.deepcopy(summary)
    t_last = float(tr["t"][-1])
    su["state_sequence"] = [e for e in summary["state_sequence"] if e["t"] <= t_last] + \
        [{"t": t_last, "event": "collapse", "arg": 0}]
    su.update(steps=0, fell=True, fall={"t": t_last, "state": "TOE", "reason": "collapse"}, t_end=t_last)
    return tr, su


def tiled(traj, summary, k=3, dx=0.8):
    """k copies of the run one after the other (x shifted; a swap at each seam where the support
    side changes): a fake walk with complete steps, to exercise the per-step figures."""
    t = traj["t"]
    T = float(t[-1] + (t[1] - t[0]))
    out = {}
    for n, v in traj.items():
        if n in ("point_names", "contact_names"):
            out[n] = v
            continue
        parts = []
        for c in range(k):
            x = np.array(v, dtype=float if n not in ("phase", "ds", "side", "slip") else int, copy=True)
            if n in ("t", "drmsi_t"):
                x = x + c * T
            elif n in ("head", "neck"):
                x[:, 0] += c * dx
            elif n == "points":
                x[:, :, 0] += c * dx
            elif n in ("q", "swap_q"):
                if len(x):
                    x[:, 0] += c * dx
            parts.append(x)
        out[n] = np.concatenate(parts)
    su = copy.deepcopy(summary)
    seq = []
    for c in range(k):
        if c and traj["side"][-1] != traj["side"][0]:
            seq.append({"t": c * T, "event": "swap", "arg": 0})
        seq += [dict(e, t=e["t"] + c * T) for e in summary["state_sequence"]
                if e["event"] not in ("collapse", "liftoff", "failure")]
    su.update(state_sequence=seq, fell=False, fall=None, steps=sum(e["event"] == "swap" for e in seq),
              t_end=float(out["t"][-1]))
    return out, su


# -- world placement ------------------------------------------------------------------------------
FLAT, TOE = walk.lib.DRM_WALKER_FLAT, walk.lib.DRM_WALKER_TOE


def test_run_covers_both_sides_and_both_models(run950):
    traj, _ = run950
    assert set(np.unique(traj["side"])) == {0, 1}
    assert np.any(traj["phase"] == FLAT) and np.any(traj["phase"] == TOE)
    st = W.state_index(traj)
    for i in range(0, len(st), 37):
        assert W.STATE_NAMES[st[i]] == walk.state_label(int(traj["phase"][i]), int(traj["ds"][i]), int(traj["slip"][i]))


def test_model_frame_points_land_on_recorded_world_points(run950):
    """measure()'s positions (support-rooted model frame) moved by the root's pose (translation
    and pitch), y negated in left support, are the recorded true-world points; without the mirror,
    or without the root's pitch, they are not."""
    traj, _ = run950
    names = [str(n) for n in traj["point_names"]]
    side, phase = traj["side"], traj["phase"]
    checked = set()
    ry = walk.ROOT[3]
    for s in (0, 1):
        for ph in (FLAT, TOE):
            rows = np.flatnonzero((side == s) & (phase == ph))
            if not len(rows):
                continue
            for i in rows[[0, len(rows) // 2, -1]]:
                q = traj["q"][i]
                r = W.measure_row(q, ph)
                which = gait.drm_model_for(ph)
                common = [n for n in names if n in r["positions"]]
                assert len(common) >= 20
                for n in common:
                    w = W.model_to_world(r["positions"][n], q, s, which)
                    np.testing.assert_allclose(w, traj["points"][i][names.index(n)], atol=1e-9, err_msg=n)
                if s == 1:  # the mirror matters: unmirrored, the points are off by 2|y|
                    raw = np.array([W.model_to_world(r["positions"][n], q, 0, which) for n in common])
                    rec = np.array([traj["points"][i][names.index(n)] for n in common])
                    assert np.max(np.abs(raw - rec)) > 0.1
                if which == "toe" and abs(q[ry]) > 1e-3:  # the pitch matters where the root is not level
                    q0 = q.copy()
                    q0[ry] = 0.0
                    lev = np.array([W.model_to_world(r["positions"][n], q0, s, which) for n in common])
                    rec = np.array([traj["points"][i][names.index(n)] for n in common])
                    assert np.max(np.abs(lev - rec)) > 1e-4
                geo = W.frame_geometry(traj, int(i))
                assert geo["error"] is None
                for p, e in geo["ell"].items():
                    if p in names:
                        np.testing.assert_allclose(e["c"], traj["points"][i][names.index(p)], atol=1e-9)
                checked.add((s, ph))
    assert checked == {(0, FLAT), (0, TOE), (1, FLAT), (1, TOE)}


def test_mirrored_ellipse_matrix_is_the_drm_of_the_mirrored_jacobians(run950):
    """True-world point p_w = S R p_model (+ const) in left support, R the root's pitch, so
    J_w = S R J; the DRM of the turned and mirrored Jacobians is S R A (the projector is
    unchanged): matrix_to_world."""
    traj, _ = run950
    i = int(np.flatnonzero((traj["side"] == 1) & (traj["phase"] == TOE))[0])
    q = traj["q"][i]
    m = Model("humanoid_r_toe")
    qm = q[walk.IDX["q1"]:]
    M = m.mass_matrix(qm)
    Jh = m.jacobian(qm, "head")[:3]
    R = W._root_pose(q)[0]
    for p in ("wrist_s", "knee_f", "thorax"):
        Jj = m.jacobian(qm, p)[:3]
        A = drm(M, Jj, Jh, DEFAULT_RTOL).matrix
        Aw = drm(M, S @ R @ Jj, S @ R @ Jh, DEFAULT_RTOL).matrix
        np.testing.assert_allclose(W.matrix_to_world(A, 1, q), Aw, atol=1e-9 * max(1.0, np.abs(A).max()))
        np.testing.assert_allclose(W.matrix_to_world(A, 0), A)
    # and the flip is not a no-op for the arms: their ellipsoids have a y extent
    A = drm(M, m.jacobian(qm, "wrist_s")[:3], Jh, DEFAULT_RTOL).matrix
    assert np.abs(A[1]).max() > 1e-3 * np.abs(A).max()
    geo = W.frame_geometry(traj, i)
    r = W.measure_row(q, traj["phase"][i])
    np.testing.assert_allclose(geo["ell"]["wrist_s"]["A"], S @ R @ r["points"]["wrist_s"]["matrix"])


def test_frame_drmsi_matches_the_recorded_drmsi(run950):
    traj, _ = run950
    t = traj["t"]
    ok = np.flatnonzero(np.isfinite(traj["drmsi"]))
    assert len(ok) > 3
    for k in (ok[0], ok[len(ok) // 2], ok[-1]):
        i = int(np.flatnonzero(t == traj["drmsi_t"][k])[0])
        assert W.frame_geometry(traj, i)["drmsi"] == pytest.approx(traj["drmsi"][k], rel=1e-9)


# -- the figures ------------------------------------------------------------------------------------
@pytest.mark.slow
def test_write_figures_writes_every_file(run950, tmp_path):
    traj, summary = run950
    paths = W.write_figures(tmp_path, traj, summary, **FAST)
    assert [p.name for p in paths] == FILES
    for p in paths:
        assert p.parent == tmp_path and p.exists() and p.stat().st_size > 0
    for n in PNGS:
        check_png(tmp_path / n)
    h = check_html(tmp_path / "walk.html", n_frames=FAST["anim_frames"])
    assert "mean DRMSI over the run" in h and "steps walked: %d" % summary["steps"] in h
    # the animation ends at the end of the run
    assert f"{traj['t'][-1]:.3f} s" in h


@pytest.mark.slow
def test_animation_size_and_frames(run950, tmp_path):
    traj, summary = run950
    (p,) = W.write_animation(tmp_path, traj, summary, frames=12, dt=0.05, dpi=50)
    check_html(p, n_frames=12)
    (g1, g2) = W.write_animation(tmp_path / "g", traj, summary, frames=4, dt=0.2, gif=True, dpi=40)
    assert g2.name == "walk.gif" and g2.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


@pytest.mark.slow
def test_step_selection_and_step_figures_with_complete_steps(run950, tmp_path):
    n_run = sum(e["event"] == "swap" for e in run950[1]["state_sequence"])
    seam = int(run950[0]["side"][-1] != run950[0]["side"][0])
    traj, summary = tiled(*run950, k=3)
    sw = W.swap_times(traj, summary)
    assert len(sw) == 3 * n_run + 2 * seam >= 2  # the run's swaps in each copy, one at each seam
    t0, t1, complete, _ = W.select_step(traj, summary)
    assert complete and (t0, t1) == (sw[-2], sw[-1])
    _, curves, G = W.step_phase_curves(traj, summary)
    assert len(curves) == len(sw) - 1 and G.shape == (len(sw) - 1, 101)
    for p, _ in curves:
        assert p.min() >= 0.0 and p.max() < 1.0
    rows, which = W._neck_window(traj, dict(summary, limit_cycle_step=2))  # Fig. 12 drops the transient
    assert traj["t"][rows[0]] >= sw[1] and traj["t"][rows[0]] - sw[1] < 0.0031 and rows[-1] == len(traj["t"]) - 1
    assert len(W._neck_window(traj, summary)[0]) == len(traj["t"])  # fewer than 21 steps: all of it
    rows = W._frame_rows(traj["t"], t0, t1, 6)
    assert len(rows) == 6 and traj["t"][rows[0]] >= t0 - 1e-9 and traj["t"][rows[-1]] <= t1 + 1e-9
    w = []
    W.fig_states(tmp_path / "s.png", traj, summary, w, dpi=50)
    W.fig_drmsi_step(tmp_path / "d.png", traj, summary, w, dpi=50)
    for p in w:
        check_png(p)
    # the summary's event list is capped (bindings.walk keeps 2000): swaps still found from `side`
    su = copy.deepcopy(summary)
    last_swap = max(i for i, e in enumerate(su["state_sequence"]) if e["event"] == "swap")
    su["state_sequence"] = su["state_sequence"][:last_swap - 2]
    np.testing.assert_allclose(W.swap_times(traj, su), sw, atol=0.0031)


@pytest.mark.slow
def test_run_that_falls_before_the_first_step_still_draws_everything(run950, tmp_path):
    traj, summary = truncated_before_first_swap(*run950)
    assert W.fall_note(summary).endswith("before the first step")
    assert len(W.swap_times(traj, summary)) == 0
    t0, t1, complete, _ = W.select_step(traj, summary)
    assert not complete and (t0, t1) == (traj["t"][0], traj["t"][-1])
    paths = W.write_figures(tmp_path, traj, summary, **FAST)
    assert [p.name for p in paths] == FILES
    for n in PNGS:
        check_png(tmp_path / n)
    h = check_html(tmp_path / "walk.html", n_frames=FAST["anim_frames"])
    assert f"fell at t = {summary['fall']['t']:.3f} s" in h and "before the first step" in h


@pytest.mark.slow
def test_missing_data_is_drawn_with_a_note(run950, tmp_path):
    traj, summary = run950
    nod = dict(traj, drmsi_t=np.zeros(0), drmsi=np.zeros(0))
    w = []
    W.fig_drmsi(tmp_path / "a.png", nod, summary, w, dpi=50)
    W.fig_drmsi_step(tmp_path / "b.png", nod, summary, w, dpi=50)
    for p in w:
        check_png(p)
    empty = {"t": np.zeros(0), "q": np.zeros((0, walk.NV)), "qd": np.zeros((0, walk.NV)),
             "phase": np.zeros(0, int), "ds": np.zeros(0, int), "slip": np.zeros(0, int), "side": np.zeros(0, int),
             "neck": np.zeros((0, 3)), "head": np.zeros((0, 3)), "points": np.zeros((0, 23, 3)),
             "point_names": traj["point_names"], "drmsi_t": np.zeros(0), "drmsi": np.zeros(0)}
    su = {"steps": 0, "fell": True, "fall": {"t": 0.0, "state": "FLAT", "reason": "failure"}, "t_end": 0.0,
          "state_sequence": [{"t": 0.0, "event": "failure", "arg": 0}], "kp": [20, 290, 950]}
    paths = W.write_figures(tmp_path / "empty", empty, su, **FAST)
    assert [p.name for p in paths] == FILES
    for n in PNGS:
        check_png(tmp_path / "empty" / n)
    h = check_html(tmp_path / "empty" / "walk.html", n_frames=0)
    assert "empty trajectory" in h and "before the first step" in h


@pytest.mark.slow
def test_write_comparison(run950, tmp_path):
    low = gait.run(gain=300, steps=3, max_time=3.5, progress=False)  # collapses within ~1 s
    assert low["summary"]["fell"]
    traj, summary = run950
    nod = dict(traj, drmsi_t=np.zeros(0), drmsi=np.zeros(0))
    runs = {"300": (low["trajectory"], low["summary"]), "950": (traj, summary), "900": (nod, summary),
            "1100": tiled(traj, summary, k=2)}
    paths = W.write_comparison(tmp_path, runs, dpi=50)
    assert [p.name for p in paths] == ["drmsi_gains.png", "neck_gains.png", "fig14_gains.png", "drmsi_links.png"]
    for p in paths:
        check_png(p)
    paths = W.write_comparison(tmp_path / "none", {}, dpi=50)
    for p in paths:
        check_png(p)


@pytest.mark.slow
def test_no_pyplot_figures_left_open(run950, tmp_path):
    import matplotlib
    import matplotlib.pyplot as plt

    assert matplotlib.get_backend().lower() == "agg"
    before = len(plt.get_fignums())
    W.fig_states(tmp_path / "s.png", *run950, [], dpi=40)
    W.write_animation(tmp_path, *run950, frames=3, dpi=40)
    assert len(plt.get_fignums()) == before


def test_event_names_come_from_the_c_enum():
    """Every event the figures style is one the C logs (walk.EVENTS, read from walker.h) or one
    events() derives; the derived ones are produced from C events."""
    from bindings.humanoid import gait, walker as walk
    known = set(walk.EVENTS.values()) | set(W.DERIVED_EVENTS)
    assert set(W.EVENT_STYLE) <= known, set(W.EVENT_STYLE) - known
    seq = [{"event": "touchdown", "arg": "heel_f", "t": 0.1}, {"event": "release", "arg": "toe_f", "t": 0.2},
           {"event": "swap", "arg": 1, "t": 0.3}]
    assert [e["event"] for e in W.events({"state_sequence": seq})] == ["heel_strike", "release_f", "swap"]
    assert set(walk.PHASES.values()) == {"FLAT", "TOE", "HEEL", "AIR"}


@pytest.mark.slow
def test_the_library_never_imports_a_study():
    """bindings.humanoid and bindings.figures are libraries: the studies (bindings.sweep.*) import
    them, never the other way round."""
    import subprocess
    import sys
    code = ("import sys, bindings.humanoid.walker, bindings.humanoid.gait, bindings.figures.walk; "
            "bad = sorted(m for m in sys.modules if m.startswith('bindings.sweep')); "
            "print(bad); raise SystemExit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("make", ["missing", "not_a_walk"])
def test_the_command_names_run_dir_when_it_holds_no_walk(tmp_path, make):
    """python -m bindings.figures.walk RUN_DIR: a folder without a walk, or with files that are not
    one, is refused in one line naming run_dir (exit 2), never a traceback, and nothing is written."""
    import subprocess
    import sys

    run = tmp_path / "run"
    if make == "not_a_walk":
        run.mkdir()
        (run / "summary.json").write_text("{")
        (run / "trajectory.npz").write_bytes(b"not an npz")
    p = subprocess.run([sys.executable, "-m", "bindings.figures.walk", str(run)], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    assert "error: run_dir: " in p.stderr and "Traceback" not in p.stderr
    assert not (run / "figures").exists()


def test_the_trajectory_file_loads_back_bit_for_bit_and_smaller(run950, tmp_path):
    """write_run's trajectory.npz is an ordinary .npz to np.load: every array back with its dtype,
    shape and bits; smaller than np.savez_compressed's of the same arrays; a rewrite is
    byte-identical (no timestamps)."""
    traj, _ = run950
    a, b, c = tmp_path / "a.npz", tmp_path / "b.npz", tmp_path / "c.npz"
    with open(a, "wb") as f:
        W.save_trajectory(f, traj)
    with open(b, "wb") as f:
        W.save_trajectory(f, traj)
    np.savez_compressed(c, **traj)
    assert a.read_bytes() == b.read_bytes()
    assert a.stat().st_size < 0.9 * c.stat().st_size, (a.stat().st_size, c.stat().st_size)
    back = np.load(a)
    assert set(back.files) == set(traj)
    for k, v in traj.items():
        v = np.asarray(v)
        assert back[k].dtype == v.dtype and back[k].shape == v.shape, k
        assert np.ascontiguousarray(back[k]).tobytes() == np.ascontiguousarray(v).tobytes(), k


def test_means_shown_skip_the_undefined_drmsi_samples():
    """The DRMSI is NaN where no support model applies (heel alone, air): the means a figure or
    the page shows are over the defined samples and say how many; never "nan"."""
    m, k, n = W.drmsi_mean(np.array([1.0, np.nan, 3.0]))
    assert (m, k, n) == (2.0, 2, 3)
    assert "nan" not in W._mean_words(np.array([1.0, np.nan, 3.0]))
    assert "2 defined samples of 3" in W._mean_words(np.array([1.0, np.nan, 3.0]))
    assert W.drmsi_mean(np.array([np.nan]))[0] is None
    facts = W._run_facts({"steps": 2}, {"drmsi_t": np.arange(3.0), "drmsi": np.array([1.0, np.nan, 3.0])})
    assert "nan" not in facts and "mean DRMSI over the run 2" in facts


def test_the_transient_label_names_the_steps_it_covers(run950):
    """Fig. 13's faint transient ends where the limit cycle starts, not at the paper's step 20."""
    traj, summary = run950
    s = dict(summary, limit_cycle_step=4)
    rows, which, last = W._neck_window_steps(traj, s)
    assert last == 3 and "from step 4" in which
    assert W._neck_window_steps(traj, dict(summary, limit_cycle_step=None))[2] is None

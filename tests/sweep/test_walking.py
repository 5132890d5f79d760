"""python -m bindings.sweep walking (bindings/sweep/walking.py): the gain table of short walks, and
exit status 3 when an invariant fails."""
from __future__ import annotations

import pytest

pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait  # noqa: E402


def test_sweep_walking_writes_the_gain_table(tmp_path):
    import json
    from bindings.sweep import __main__ as sweep
    rc = sweep.main(["walking", "--out", str(tmp_path), "--quiet", "--walking-steps", "2", "--walking-no-figures",
                     "--walking-gains", "1100", "900"])
    assert rc == 0
    d = json.loads((tmp_path / "walking" / "comparison.json").read_text())
    assert [r["gain"] for r in d["rows"]] == [1100.0, 900.0]
    for r in d["rows"]:
        assert r["invariants_ok"] is True
    md = (tmp_path / "walking" / "comparison.md").read_text()
    assert "| 1100 |" in md and "| 900 |" in md
    # the locked moments, the limit-cycle onsets and the DRMSI by link, with the readings' orderings
    for r in d["rows"]:
        assert r["locked_moments"]["roll"]["max_Nm"] > 0 and set(r["limit_cycle_onsets"]) == {"0.01", "0.001", "0.0001"}
        assert abs(sum(r["drmsi_by_link"]["share_run"].values()) - 1) < 1e-9
    assert set(d["drmsi_readings"]) == {"unit", "hundredfold", "ellipsoids_3d", "without_toe_links", "toe_contact",
                                        "com_points"}
    assert "over capacity" in md and "DRMSI by link" in md and "without links 7-8" in md
    assert "nan" not in md.replace("n/a", "")
    # the 6-coordinate model's table beside it: no locked coordinate, so no locked moment
    d6 = json.loads((tmp_path / "walking" / "6dof" / "comparison.json").read_text())
    assert d6["root"] == "6dof" and d6["model"] == "humanoid_r_free"
    assert [r["gain"] for r in d6["rows"]] == [1100.0, 900.0]
    for r in d6["rows"]:
        assert r["invariants_ok"] is True and r["locked_moments"] is None
    assert "| 1100 |" in (tmp_path / "walking" / "6dof" / "comparison.md").read_text()


def test_sweep_walking_exits_3_when_an_invariant_fails(tmp_path, monkeypatch, capsys):
    from bindings.sweep import __main__ as sweep
    real = gait.run
    monkeypatch.setattr(gait, "run", lambda **kw: real(fault="no_swing_floor", **kw))
    rc = sweep.main(["walking", "--out", str(tmp_path), "--quiet", "--walking-steps", "2", "--walking-no-figures",
                     "--walking-gains", "1100", "--walking-max-time", "3", "--walking-roots", "4dof"])
    assert rc == 3 and "invariant failed" in capsys.readouterr().err
    assert "FAILED: floor_min_z_m" in (tmp_path / "walking" / "comparison.md").read_text()


def test_sweep_walking_runs_the_settings_closest_to_the_paper(tmp_path):
    """The 4dof model's second settings set (search.PAPER_CLOSEST) runs beside the defaults into
    walking/paper_closest/, and walking/paper.md gives both sets' distances to the paper's figures
    and the added mechanisms' work share."""
    import json
    from bindings.humanoid import search
    from bindings.sweep import __main__ as sweep
    rc = sweep.main(["walking", "--out", str(tmp_path), "--quiet", "--walking-steps", "2", "--walking-no-figures",
                     "--walking-gains", "1100", "--walking-roots", "4dof"])
    assert rc == 0
    d = json.loads((tmp_path / "walking" / "paper.json").read_text())
    c = d["paper_closest"]
    assert c["point"] == search.PAPER_CLOSEST and c["command"]
    assert set(d["sets"]) == {"defaults", "paper_closest"} and d["paper"]["stride_m"] == 0.43
    dc = json.loads((tmp_path / "walking" / "paper_closest" / "comparison.json").read_text())
    # its runs keep no trajectory (python -m bindings.walk --settings paper_closest writes one)
    assert not (tmp_path / "walking" / "paper_closest" / "gain_1100" / "trajectory.npz").exists()
    assert (tmp_path / "walking" / "gain_1100" / "trajectory.npz").exists()
    s = json.loads((tmp_path / "walking" / "paper_closest" / "gain_1100" / "summary.json").read_text())
    kw = search.closest_kwargs(1100.0)
    assert s["params"]["v_d"] == kw["v_d"] and s["params"]["target_lead"] == kw["target_lead"]
    assert s["params"]["k_trunk"] == kw.get("k_trunk", s["params"]["k_trunk"])
    assert dc["rows"][0]["invariants_ok"] is True
    assert 0.0 <= dc["rows"][0]["added_work_share"] < 1.0
    md = (tmp_path / "walking" / "paper.md").read_text()
    assert "| defaults | 1100 |" in md and "| paper_closest | 1100 |" in md and "(paper 0.43)" in md
    assert "nan" not in md.replace("n/a", "")
    # the defaults alone: no paper.md, no paper_closest folder
    rc = sweep.main(["walking", "--out", str(tmp_path / "b"), "--quiet", "--walking-steps", "1",
                     "--walking-no-figures", "--walking-gains", "1100", "--walking-roots", "4dof",
                     "--walking-settings", "defaults"])
    assert rc == 0 and not (tmp_path / "b" / "walking" / "paper.md").exists()
    assert not (tmp_path / "b" / "walking" / "paper_closest").exists()


def test_walk_runs_the_settings_closest_to_the_paper(tmp_path, capsys):
    """python -m bindings.walk --settings paper_closest runs search.PAPER_CLOSEST (an option given
    beside it wins) and writes its trajectory."""
    import json
    from bindings import walk
    from bindings.humanoid import search
    rc = walk.main(["--settings", "paper_closest", "--steps", "2", "--gain", "950", "--k-trunk", "150", "--no-figures",
                    "--no-progress", "--out", str(tmp_path / "w")])
    assert rc == 0
    s = json.loads((tmp_path / "w" / "summary.json").read_text())
    kw = search.closest_kwargs(950.0)
    assert s["params"]["v_d"] == kw["v_d"] and s["params"]["amp_f6"] == kw["amp_f6"] and s["params"]["k_trunk"] == 150.0
    assert s["initial"]["crouch"] == kw["crouch"] and s["kp"][2] == 950.0
    assert (tmp_path / "w" / "trajectory.npz").exists()

"""python -m bindings.sweep humanoid (bindings/sweep/humanoid.py): a short study writes its summary
and figures, and the paper's check holds."""
from __future__ import annotations

import json

import pytest


@pytest.mark.slow
def test_sweep_writes_summary_and_figures(tmp_path):
    import argparse

    from bindings.sweep import humanoid as study

    ap = argparse.ArgumentParser()
    study.add_arguments(ap)
    args = ap.parse_args(["--humanoid-postures", "crouched", "toe_off", "--humanoid-crouch-steps", "3",
                          "--humanoid-weights", "hundredfold"])
    args.quiet = True
    summary = study.run(tmp_path, args)
    d = tmp_path / "humanoid"
    on_disk = json.loads((d / "summary.json").read_text())
    assert on_disk["paper_check"]["holds"] is True
    assert set(on_disk["postures"]) == {"crouched", "toe_off"}
    assert set(on_disk["postures"]["crouched"]["variants"]) == {"flat", "toe"}
    assert set(on_disk["postures"]["toe_off"]["variants"]) == {"toe"}  # heel off: no flat foot
    for f in summary["figures"]:
        assert (d / f).stat().st_size > 10_000
    r = on_disk["postures"]["crouched"]["variants"]["toe"]
    assert set(r["links"]) == {str(j) for j in range(1, 18)}
    assert set(on_disk["postures"]["crouched"]["variants"]["flat"]["links"]) == {str(j) for j in range(2, 18)}
    total = sum(100.0 ** l["rank"] * l["volume"] for l in r["links"].values())
    assert r["drmsi"] == pytest.approx(total, rel=1e-12)
    assert r["points"]["knee_s"]["rank"] == 2
    assert on_disk["postures"]["crouched"]["variants"]["flat"]["points"]["knee_s"]["rank"] == 1

"""The humanoids atlas' figures: drawn from a real study, non-empty PNGs; a failed robot left out."""
from __future__ import annotations

import pytest

from bindings.figures import humanoids as figures
from bindings.sweep import humanoids as H

ST = {"robots": ["paper"], "hand": False, "crouch_steps": 3, "crouch_max": 0.3, "climb_steps": 5, "rtol": 1e-9}


@pytest.fixture(scope="module")
def paper():
    return H.study_robot("paper", ST)


def test_the_three_figures_are_drawn(paper, tmp_path):
    failed = {"robot": "broken", "error": "does not load: a test's stand-in"}
    figures.draw_posture(tmp_path / "posture.png", paper)
    figures.draw_drmsi(tmp_path / "drmsi.png", [paper, failed])
    figures.draw_shares(tmp_path / "share.png", [paper, failed])
    for f in ("posture.png", "drmsi.png", "share.png"):
        data = (tmp_path / f).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, f


def test_the_class_shares_add_up(paper):
    for scheme, share in paper["posture"]["class_share"].items():
        assert abs(sum(share.values()) - 1.0) < 1e-12, scheme
    assert set(share) == set(figures.CLASSES)

"""Training sessions: careless scores worse than careful; the report opens without a server."""

import json

import pytest

from teleop.errors import UnknownChoice
from teleop.scenarios import available_scenarios
from teleop.session import available_profiles, load_profile, run_session


def test_profiles():
    assert available_profiles() == ["careful", "careless"]
    with pytest.raises(UnknownChoice, match="careful, careless"):
        load_profile("reckless")


def test_careless_scores_worse_and_the_report_is_self_contained(tmp_path):
    reports = {
        p: run_session(["overload"], p, estimator="oracle", seconds=6.0, out=tmp_path / p)
        for p in ("careful", "careless")
    }
    good, bad = reports["careful"].scores[0], reports["careless"].scores[0]
    assert bad.score < good.score
    assert bad.peak_force_true_n > good.peak_force_true_n
    page = (tmp_path / "careless" / "report.html").read_text()
    assert "data:image/png;base64," in page and "http" not in page
    rep = json.loads((tmp_path / "careless" / "report.json").read_text())
    assert rep["trainee"] == "careless" and "score_formula" in rep
    assert (tmp_path / "careless" / "overload" / "trace.csv").is_file()


@pytest.mark.slow
def test_careless_scores_worse_on_every_scenario():
    names = available_scenarios()
    scores = {
        p: {s.scenario: s.score for s in run_session(names, p, estimator="oracle").scores}
        for p in ("careful", "careless")
    }
    for name in names:
        assert scores["careless"][name] < scores["careful"][name], (name, scores)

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


def test_two_scenarios_of_one_name_are_refused_before_any_run(tmp_path):
    """Each run's folder is named by its scenario: the second would overwrite the first."""
    from teleop.errors import ConfigError

    with pytest.raises(ConfigError, match="distinct names"):
        run_session(["traction", "traction"], "careful", estimator="oracle", out=tmp_path / "s")
    assert not (tmp_path / "s").exists()


def test_a_failed_session_leaves_no_report_of_other_runs(tmp_path):
    """A session into an earlier session's folder that fails part way (an unreachable start)
    leaves no report that describes runs it overwrote; bad options fail before any folder."""
    from pathlib import Path

    from teleop.errors import ConfigError

    out = tmp_path / "s"
    run_session(["indentation"], "careful", estimator="oracle", seconds=0.4, out=out)
    assert json.loads((out / "report.json").read_text())["seed"] == 0
    toml = (Path(__file__).parents[2] / "teleop" / "scenarios" / "traction.toml").read_text()
    bad = tmp_path / "unreachable.toml"
    bad.write_text(toml.replace("tip_right_m = [0.003, -0.003, -0.119]",
                                "tip_right_m = [0.5, 0.5, -0.9]"))  # fmt: skip
    with pytest.raises(ConfigError, match=r"scenario 'traction' \[start\].*view_dir.*joint"):
        run_session(["indentation", str(bad)], "careless", estimator="oracle", seed=7,
                    seconds=0.4, out=out)  # fmt: skip
    assert not any((out / n).exists() for n in ("report.json", "report.html", "scores.png"))
    for bad_option in ({"seed": -1}, {"seconds": 0.0}):
        with pytest.raises(ConfigError):
            run_session(["indentation"], "careful", estimator="oracle", out=tmp_path / "n",
                        **{"seconds": 0.4, **bad_option})  # fmt: skip
    assert not (tmp_path / "n").exists()

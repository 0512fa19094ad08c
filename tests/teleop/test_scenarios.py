"""Scenario files: every shipped one loads; bad files name the bad key and the valid ones."""

import pytest

from teleop.errors import ScenarioFormatError, UnknownScenario
from teleop.scenarios import available_scenarios, load_scenario

SHIPPED = ["bimanual", "camera_pan", "indentation", "overload", "retraction", "traction"]

GOOD = """
name = "mine"
[start]
tip_right_m = [0.003, -0.003, -0.119]
[masters.right]
[[masters.right.segments]]
kind = "hold"
duration_s = 1.0
axes = { z = -0.3 }
"""


def test_the_shipped_scenarios():
    assert available_scenarios() == SHIPPED
    for name in SHIPPED:
        sc = load_scenario(name)
        assert sc.name == name and sc.masters and sc.duration_s > 5.0
    assert len(load_scenario("bimanual").masters) == 2


def test_a_user_file_loads(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text(GOOD)
    sc = load_scenario(p)
    assert sc.name == "mine" and sc.masters[0].segments[0].start[2] == -0.3
    assert sc.start.tissue_centre_xy_m == (0.0, 0.0)  # the fine zone at the site by default
    p.write_text(GOOD.replace("[start]", "[start]\ntissue_centre_xy_m = [-0.022, 0.004]"))
    assert load_scenario(p).start.tissue_centre_xy_m == (-0.022, 0.004)


@pytest.mark.parametrize(
    ("text", "key", "valid"),
    [
        (GOOD + "\n[loop]\nlatncy_s = 0.04\n", "loop.latncy_s", "latency_s"),
        (GOOD.replace('kind = "hold"', 'kind = "wobble"'), "segments[0].kind", "ramp"),
        (GOOD.replace("axes = { z = -0.3 }", "axes = { w = -0.3 }"), "axes.w", "pitch"),
        (GOOD.replace("[masters.right]", "[masters.third]"), "masters.third", "left"),
        (GOOD.replace("axes = { z = -0.3 }", "end = { z = 1 }"), "segments[0].end", "axes"),
        (GOOD + "\n[loop]\ncontrol_rate_hz = 70\n", "loop.control_rate_hz", "100"),
    ],
)
def test_bad_keys_name_the_key_and_the_valid_ones(tmp_path, text, key, valid):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ScenarioFormatError) as err:
        load_scenario(p)
    assert key in str(err.value) and valid in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (GOOD.replace("axes = { z = -0.3 }", "axes = { z = -3.0 }"), "segments[0]"),
        (GOOD.replace("duration_s = 1.0", "duration_s = -1.0"), "duration_s"),
        (GOOD + "\n[loop]\nlatency_s = 5.0\n", "loop.latency_s"),
        (GOOD + "\n[oracle]\nnoise_std_n = -1\n", "oracle.noise_std_n"),
        (GOOD + "\n[mapping]\ntip_speed_max_m_per_s = 1.0\n", "mapping.tip_speed_max"),
        (GOOD.replace("[masters.right]", "[masters.right]\nrate_hz = 500"), "rate_hz"),
        (GOOD.replace("[start]", "[start]\ntissue_centre_xy_m = [0.04, 0.0]"), "tissue_centre"),
        (GOOD.replace("[start]", "[start]\ntissue_centre_xy_m = [0.0]"), "tissue_centre"),
    ],
)
def test_out_of_range_values(tmp_path, text, key):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ScenarioFormatError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_scenario(p)


def test_malformed_toml_and_unknown_names(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("name = [unclosed\n")
    with pytest.raises(ScenarioFormatError, match="not valid TOML"):
        load_scenario(p)
    with pytest.raises(UnknownScenario, match="traction"):
        load_scenario("no_such_scenario")
    with pytest.raises(UnknownScenario):
        load_scenario(tmp_path / "missing.toml")

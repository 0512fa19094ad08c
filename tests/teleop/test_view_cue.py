"""The cue of one instrument (colour by band, grey when withheld as Unknown, lengths) and the
view's options."""

import math

import pytest

import teleop
from teleop.tick import InstrumentTick
from teleop.view import InvalidViewOption, ViewConfig, cue_of

CFG = ViewConfig()


def tick(band="green", est=1.0, withheld=False, true=1.1, cmd=2.0, warning=False):
    return InstrumentTick(true, est, 0.1, band, withheld, cmd, warning, (0.0, 0.0, -0.1))


@pytest.mark.parametrize(
    ("band", "withheld", "colour"),
    [
        ("green", False, "green"),
        ("yellow", False, "yellow"),
        ("red", True, "red"),  # High: the number is withheld, the band is known
        ("red", False, "red"),
        ("green", True, "grey"),  # Unknown: sigma above its gate (or upstream-flagged)
        ("yellow", True, "grey"),
        ("unknown", True, "grey"),
        ("unknown", False, "grey"),
    ],
)
def test_colour_by_band_grey_when_withheld_as_unknown(band, withheld, colour):
    assert cue_of(tick(band, withheld=withheld), CFG).colour == colour


def test_lengths_scale_with_force_and_clip_at_full_scale():
    c = cue_of(tick(est=2.0, true=3.0, cmd=-4.0), CFG)
    assert c.arrow_length_m == pytest.approx(2.0 * CFG.arrow_m_per_n)
    assert c.truth_length_m == pytest.approx(3.0 * CFG.arrow_m_per_n)
    assert c.haptic_length_m == pytest.approx(4.0 * CFG.arrow_m_per_n)  # magnitude
    big = cue_of(tick("red", est=9.0, true=12.0, withheld=True), CFG)
    assert big.arrow_length_m == pytest.approx(CFG.force_full_scale_n * CFG.arrow_m_per_n)
    assert big.truth_length_m == big.arrow_length_m
    assert cue_of(tick(est=-1.0), CFG).arrow_length_m == 0.0


def test_no_number_gives_a_grey_stub_and_no_nan():
    c = cue_of(tick("unknown", est=math.nan, withheld=True, true=math.nan, cmd=math.nan), CFG)
    assert c.colour == "grey"
    assert 0 < c.arrow_length_m < CFG.force_full_scale_n * CFG.arrow_m_per_n
    assert c.truth_length_m == 0.0 and c.haptic_length_m == 0.0


def test_warning_passes_through():
    assert cue_of(tick("red", withheld=True, warning=True), CFG).warning is True


def test_band_outside_the_contract_is_rejected():
    with pytest.raises(InvalidViewOption, match="green"):
        cue_of(tick("purple"), CFG)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("arrow_m_per_n", 0.0),
        ("live_rate_hz", 100.0),
        ("replay_rate_hz", 0.5),
        ("tissue_rate_hz", 60.0),  # above replay_rate_hz
        ("fovy_deg", 5.0),
        ("frame_max_px", 8),
        ("frame_jpeg_quality", 101),
        ("cue_offset_m", -0.01),
        ("aspect", math.nan),
        ("event_show_s", True),
    ],
)
def test_config_rejects_out_of_range(field, value):
    with pytest.raises(InvalidViewOption) as err:
        ViewConfig(**{field: value})
    assert err.value.name == err.value.field == field and "valid:" in str(err.value)
    assert isinstance(err.value, teleop.ConfigError)

"""One configuration-error name per package: `<package>.ConfigError(field, value, valid)`.

Each is its package's root error, keeps field, value and valid (the valid range, or the list
of valid choices) and names all three in its one-line message. The older names stay
subclasses (robot: InvalidGeometry, InvalidArgument, InvalidSimOption; perception:
UnknownChoice) or aliases (perception: InvalidConfig), so code catching them keeps working.
Each is raised here by a real bad configuration of its package.
"""

import math

import pytest

import haptics
import perception
import robot
import teleop
from haptics.errors import HapticsError
from perception.errors import PerceptionError
from robot.errors import RobotError
from teleop.errors import TeleopError

PACKAGES = [(robot, RobotError), (haptics, HapticsError), (perception, PerceptionError)]
PACKAGES += [(teleop, TeleopError)]


@pytest.mark.parametrize(("package", "root"), PACKAGES, ids=lambda x: x.__name__)
def test_one_config_error_per_package_carrying_field_value_and_choices(package, root):
    cls = package.ConfigError
    assert cls.__module__ == f"{package.__name__}.errors" and issubclass(cls, root)
    err = cls("mode", "fast", ["lockstep", "real_time"])
    assert (err.field, err.value, err.valid) == ("mode", "fast", ["lockstep", "real_time"])
    assert str(err) == "mode='fast' is invalid; valid: lockstep, real_time"
    assert "\n" not in str(err)
    err = cls("rate_hz", -1.0, "> 0 Hz")
    assert (err.field, err.value, err.valid) == ("rate_hz", -1.0, "> 0 Hz")
    assert str(err) == "rate_hz=-1.0 is invalid; valid: > 0 Hz"


def test_robot_config_errors_old_names_are_config_errors():
    from robot.errors import ConfigError, InvalidArgument, InvalidGeometry, InvalidSimOption
    from robot.geometry import ParaSilsrobGeometry
    from robot.sim.simulation import SimConfig

    for old in (InvalidArgument, InvalidGeometry, InvalidSimOption):
        assert issubclass(old, ConfigError)
    with pytest.raises(ConfigError) as err:
        SimConfig(render_size_px=8)
    assert type(err.value) is InvalidSimOption
    assert (err.value.field, err.value.option, err.value.value) == ("render_size_px",) * 2 + (8,)
    with pytest.raises(ConfigError) as err:
        ParaSilsrobGeometry(rail_z_min_m=1.0)
    assert type(err.value) is InvalidGeometry and err.value.field == "rail_z_min_m"
    assert err.value.valid == err.value.reason and "valid" in str(err.value)


def test_haptics_config_error_from_a_config():
    with pytest.raises(haptics.ConfigError) as err:
        haptics.HapticConfig(gain=-1.0)
    assert err.value.field == "gain" and err.value.value == -1.0 and err.value.valid


def test_perception_config_error_and_its_old_names():
    from perception.errors import ConfigError, InvalidConfig, UnknownChoice
    from perception.runtime.guardrails import GuardrailConfig

    assert InvalidConfig is ConfigError and issubclass(UnknownChoice, ConfigError)
    with pytest.raises(ConfigError) as err:
        GuardrailConfig(high_force_n=6.0)
    assert err.value.field == "high_force_n" and err.value.value == 6.0
    from perception.data.perturb import perturb

    with pytest.raises(ConfigError) as err:
        perturb(None, "fog", 1, None)
    assert type(err.value) is UnknownChoice
    assert err.value.field == err.value.what == "perturbation" and err.value.value == "fog"
    assert err.value.valid == err.value.choices and "motion_blur" in err.value.choices


def test_teleop_config_error_is_what_the_cli_turns_into_exit_2():
    from teleop.cli import _user_errors

    assert issubclass(teleop.ConfigError, _user_errors())
    assert math.isnan(teleop.ConfigError("dt_s", math.nan, "> 0 s").value)

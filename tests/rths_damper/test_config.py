"""PlantConfig: defaults from the report, validation errors naming the dotted field."""

import pytest

from rths_damper.config import (AmplifierConfig, CoilConfig, DamperConfig, LimitsConfig,
                                PlantConfig)


def test_defaults_are_the_report_values():
    c = PlantConfig()
    assert c.coil.resistance_ohm == 4.8
    assert dict(c.coil.inductance_points) == {1.0: 5.0, 2.0: 3.0}
    assert c.amplifier.supply_voltage_V == 80.0 and c.amplifier.tvs_clamp_V == 75.0
    assert c.amplifier.voltage_limit_V == 75.0
    assert c.amplifier.current_limit_A == 7.5
    assert c.amplifier.gain_A_per_V * 5.0 == pytest.approx(7.5)  # 5 V full scale -> 7.5 A
    assert (c.damper.current_min_A, c.damper.current_max_A) == (0.0, 2.5)
    assert c.damper.m0_unit == "kN*s^2/mm"
    assert c.limits.stroke_m == pytest.approx(0.584 / 2)
    assert c.limits.force_N == 200e3


def test_from_dict_roundtrip_and_partial_sections():
    c = PlantConfig.from_dict({"damper": {"substeps": 4}, "coil": {"inductance_points": [[0.5, 6], [2, 3]]}})
    assert c.damper.substeps == 4 and c.damper.scheme == "ros2"
    assert c.coil.inductance_points == ((0.5, 6.0), (2.0, 3.0))
    assert PlantConfig.from_dict(c.to_dict()) == c
    assert PlantConfig.from_dict(None) == PlantConfig()
    assert c.replace(limits={"force_N": 1e5}).limits.force_N == 1e5


@pytest.mark.parametrize(
    "mapping, message",
    [
        ({"coil": {"resistance_ohm": -1}}, "plant.coil.resistance_ohm: must be > 0"),
        ({"coil": {"resistance_ohm": "abc"}}, "plant.coil.resistance_ohm: must be a number"),
        ({"coil": {"inductance_points": [[1, 5], [0.5, 3]]}}, "plant.coil.inductance_points[1][0]"),
        ({"coil": {"inductance_points": [[1, -5]]}}, "plant.coil.inductance_points[0][1]: must be > 0"),
        ({"amplifier": {"tvs_clamp_V": 0}}, "plant.amplifier.tvs_clamp_V: must be > 0"),
        ({"amplifier": {"substeps": 0}}, "plant.amplifier.substeps: must be >= 1"),
        ({"amplifier": {"max_duty": 1.5}}, "plant.amplifier.max_duty"),
        ({"amplifier": {"input_min_V": 6}}, "plant.amplifier.input_max_V"),
        ({"damper": {"scheme": "magic"}}, "plant.damper.scheme: must be one of"),
        ({"damper": {"m0_unit": "lb"}}, "plant.damper.m0_unit"),
        ({"damper": {"current_max_A": -1}}, "plant.damper.current_max_A"),
        ({"damper": {"substeps": 2.5}}, "plant.damper.substeps: must be an integer"),
        ({"damper": {"nope": 1}}, "plant.damper.nope: unknown key"),
        ({"actuator": {"delay_s": -0.1}}, "plant.actuator.delay_s: must be >= 0"),
        ({"actuator": {"compensation": "magic"}}, "plant.actuator.compensation"),
        ({"limits": {"force_N": float("nan")}}, "plant.limits.force_N: must be finite"),
        ({"limits": {"interlock_scope": "some"}}, "plant.limits.interlock_scope"),
        ({"sensor": {}}, "plant.sensor: unknown key"),
        ({"coil": 3}, "plant.coil: must be a mapping"),
    ],
)
def test_errors_name_the_dotted_field(mapping, message):
    with pytest.raises(ValueError) as err:
        PlantConfig.from_dict(mapping)
    assert str(err.value).startswith(message)


def test_where_prefix_is_used():
    with pytest.raises(ValueError, match=r"^scenario\.plant\.coil\.resistance_ohm: must be > 0"):
        PlantConfig.from_dict({"coil": {"resistance_ohm": 0}}, where="scenario.plant")


def test_direct_construction_validates():
    with pytest.raises(ValueError, match="resistance_ohm"):
        CoilConfig(resistance_ohm=0)
    with pytest.raises(ValueError, match="substeps"):
        DamperConfig(substeps=0)
    with pytest.raises(ValueError, match="stroke_m"):
        LimitsConfig(stroke_m=-1)
    with pytest.raises(ValueError, match="gain_A_per_V"):
        AmplifierConfig(gain_A_per_V=0)
